import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.core.dubins import WORDS, dubins_all, dubins_shortest, dubins_word
from gcs_planner.core.segments import Arc, Line, path_length, sample_path
from tests.checkers import assert_tangent_continuous, assert_turn_radius

coord = st.floats(-50, 50, allow_nan=False)
heading = st.floats(-math.pi, math.pi, allow_nan=False)
radius = st.floats(0.5, 10, allow_nan=False)
pose = st.tuples(coord, coord, heading)


def _heading_err(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


@settings(max_examples=300, deadline=None)
@given(pose, pose, radius)
def test_every_feasible_word_reaches_the_goal_pose(start, goal, r):
    paths = dubins_all(start, goal, r)
    assert paths, "LSL/RSR always exist"
    for p in paths:
        x, y, h = p.end_pose()
        assert math.hypot(x - goal[0], y - goal[1]) < 1e-6, p.word
        assert _heading_err(h, goal[2]) < 1e-6, p.word
        segs = p.segments()
        assert math.isclose(path_length(segs), p.length_m, abs_tol=1e-9)
        assert_turn_radius(segs, r)
        assert_tangent_continuous(segs)


@settings(max_examples=300, deadline=None)
@given(pose, pose, radius)
def test_shortest_is_no_longer_than_any_other_word(start, goal, r):
    best = dubins_shortest(start, goal, r)
    paths = dubins_all(start, goal, r)
    for p in paths:
        assert best.length_m <= p.length_m + 1e-9
    # exactly the first shortest of all words (ties to WORDS' order), and each word as dubins_word solves it
    assert best == min(paths, key=lambda p: p.length_m)
    assert paths == [p for p in (dubins_word(start, goal, r, w) for w in WORDS) if p is not None]


def test_straight_ahead_is_a_straight_line():
    p = dubins_shortest((0, 0, 0), (10, 0, 0), 2.0)
    assert p.length_m == pytest.approx(10.0)
    assert all(isinstance(s, Line) for s in p.segments())


def test_u_turn_at_twice_the_radius_is_a_semicircle():
    p = dubins_shortest((0, 0, math.pi / 2), (4, 0, -math.pi / 2), 2.0)
    assert p.length_m == pytest.approx(2 * math.pi)
    assert p.word in ("RSR", "RLR")
    arcs = [s for s in p.segments() if isinstance(s, Arc)]
    assert sum(abs(a.sweep_rad) for a in arcs) == pytest.approx(math.pi)


def test_all_six_words_are_solved():
    # Close poses with opposite headings make the CCC words feasible.
    found = {p.word for p in dubins_all((0, 0, 0), (1.0, 0.5, math.pi), 2.0)}
    found |= {p.word for p in dubins_all((0, 0, 0), (30, 10, 1.0), 2.0)}
    assert {"RLR", "LRL"} & found and {"LSL", "RSR", "LSR", "RSL"} <= found
    assert set(found) <= set(WORDS)


def test_unknown_word_and_bad_radius_are_refused():
    with pytest.raises(ValueError, match="word"):
        dubins_word((0, 0, 0), (1, 1, 0), 1.0, "SSS")
    with pytest.raises(ValueError, match="radius_m"):
        dubins_word((0, 0, 0), (1, 1, 0), 0.0, "LSL")


@settings(max_examples=100, deadline=None)
@given(pose, pose, radius, st.sampled_from([0.01, 0.05, 0.2]))
def test_sampling_stays_within_the_chord_tolerance(start, goal, r, tol):
    segs = dubins_shortest(start, goal, r).segments()
    if not segs:  # the same pose twice: nothing to fly
        assert math.dist(start[:2], goal[:2]) < 1e-9
        return
    pts = sample_path(segs, tol)
    assert math.dist(pts[0], start[:2]) < 1e-9 and math.dist(pts[-1], goal[:2]) < 1e-6
    for seg in segs:
        if not isinstance(seg, Arc):
            continue
        own = sample_path([seg], tol)
        mids = (own[1:] + own[:-1]) / 2
        sag = seg.radius_m - ((mids[:, 0] - seg.center[0]) ** 2 + (mids[:, 1] - seg.center[1]) ** 2) ** 0.5
        assert sag.max() <= tol + 1e-9
