"""The pieces' table and the legs made of it (``core.legs``): each round of pump placement cuts
the table instead of the pieces, and must give what the cut pieces give, to the bit."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.core.legs import Pieces, command_cuts, cut_table, legs_of, route_legs
from gcs_planner.core.pace import PaceLimits, route_pace
from gcs_planner.core.route import RouteSegment
from gcs_planner.core.segments import Arc, Line, split_segment
from gcs_planner.core.spray import pump_states
from gcs_planner.core.step_areas import piece_parts
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission

ROOT = Path(__file__).resolve().parents[2]


def _split_one_by_one(pieces: list[RouteSegment], cuts: list[float]) -> list[RouteSegment]:
    """The plain reading of cutting a route: each piece, in turn, cut at the cuts strictly inside
    it (more than a nanometre from its ends), each part from the rest of the one before."""
    out, start = [], 0.0
    for r in pieces:
        end = start + r.segment.length_m
        seg, at = r.segment, start
        inside = [c for c in cuts if start + 1e-9 < c < end - 1e-9]
        for c in inside:
            a, b = split_segment(seg, c - at)
            out.append(r.on(a))
            seg, at = b, c
        out.append(r if not inside else r.on(seg))
        start = end
    return out


def _routes() -> list[list[RouteSegment]]:
    out = []
    for name in ("paper_sec4", "hedgerow"):
        stages = Stages(load_mission(ROOT / "missions" / f"{name}.toml"))
        route, _ = stages.sprayed(stages.route(), "section")
        out.append([r.sprayed(r.spraying, None) for r in route.segments])
    return out


@pytest.fixture(scope="module")
def routes() -> list[list[RouteSegment]]:
    return _routes()


def _cuts(pieces: list[RouteSegment], rng: np.random.Generator) -> list[float]:
    """Cuts anywhere, on lines and arcs, a few on the joints and a few a hair from them."""
    starts = np.concatenate(([0.0], np.cumsum([r.segment.length_m for r in pieces])))
    total = float(starts[-1])
    joints = rng.choice(starts[1:-1], 12)
    some = np.concatenate((rng.uniform(0.0, total, 60), joints, joints + 2e-10, joints - 5e-9))
    return command_cuts(total, [(float(d), True) for d in some])


_COLUMNS = ("line", "pump", "start", "end", "length_m", "speed_m_s", "center", "radius_m", "angles_rad")


def _same_table(a: Pieces, b: Pieces) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True) for name in _COLUMNS
    )


def test_a_route_cut_is_the_route_cut_piece_by_piece(routes):
    """The pieces cut at once (``pump_states``) are the pieces cut one by one, each part the same
    segment and the uncut pieces themselves."""
    rng = np.random.default_rng(3)
    for pieces in routes:
        commands = [(d, k % 2 == 0) for k, d in enumerate(_cuts(pieces, rng))]
        cut, _ = pump_states(pieces, commands)
        want = _split_one_by_one(pieces, [d for d, _ in commands])
        assert [r.segment for r in cut] == [r.segment for r in want]
        assert all((a is b) == any(a is p for p in pieces) for a, b in zip(cut, want))
        assert len(cut) > len(pieces) + 40  # the cuts cut


def test_the_cut_table_is_the_table_of_the_cut_pieces(routes):
    """Each round's table, cut from the route's own, is the table of the pieces cut: every
    column to the bit; so are the legs and the pace made of it."""
    rng = np.random.default_rng(4)
    limits = PaceLimits(4.0)
    for pieces in routes:
        table = Pieces(pieces)
        for _ in range(3):
            cuts = _cuts(pieces, rng)
            commands = [(d, bool(rng.random() < 0.5)) for d in cuts]
            cut, states = pump_states(pieces, commands)
            got = cut_table(table, pieces, cuts)
            assert _same_table(got, Pieces(cut))
            pump = np.array(states)
            for x, y in zip(legs_of(got, limits, pump), route_legs(cut, limits, states)):
                assert np.array_equal(x, y)
            a, owner_a = route_pace(got, limits, pump=states)
            b, owner_b = route_pace(cut, limits, pump=states)
            assert np.array_equal(owner_a, owner_b) and np.array_equal(a.reached_s, b.reached_s)
        assert cut_table(table, pieces, []) is table  # no cut: the table itself


def test_the_legs_of_a_table_are_each_pieces_own():
    """An arc's polygon corners and its end, a line's end unless the next line goes straight on,
    at each piece's speed (a hand-built route: a line, a straight continuation, an arc, a short
    arc under the waypoint spacing, a piece of no length)."""
    pieces = [
        RouteSegment(Line((0.0, 0.0), (10.0, 0.0)), 5.0, True, "pass"),
        RouteSegment(Line((10.0, 0.0), (20.0, 0.0)), 5.0, True, "pass"),
        RouteSegment(Arc((20.0, 5.0), 5.0, -math.pi / 2, math.pi), 3.0, False, "turn"),
        RouteSegment(Arc((20.0, 5.0), 5.0, math.pi / 2, 0.01), 3.0, False, "turn"),
        RouteSegment(Line((19.95, 10.0), (19.95, 10.0)), 3.0, False, "turn"),
        RouteSegment(Line((19.95, 10.0), (0.0, 10.0)), 5.0, True, "pass"),
    ]
    limits = PaceLimits(4.0)
    pts, speeds, owner = legs_of(Pieces(pieces), limits)
    arc = pieces[2].segment
    n = math.ceil(math.pi / (2.0 * math.acos(5.0 / (5.0 + limits.chord_tol_m))) - 1e-9)
    assert owner.tolist() == [1] + [2] * (n + 1) + [3, 5]  # the straight joint and the empty piece: none
    assert np.allclose(pts[0], (0.0, 0.0)) and np.allclose(pts[1], (20.0, 0.0))
    corners = pts[2 : 2 + n]
    assert np.allclose(np.hypot(*(corners - arc.center).T), 5.0 / math.cos(math.pi / n / 2.0))
    assert np.allclose(pts[2 + n], arc.end) and np.allclose(pts[-1], (0.0, 10.0))
    assert speeds.tolist() == [5.0] + [3.0] * (n + 2) + [5.0]
    pump = np.array([True, False, False, False, False, True])  # the joint's pump command changes
    assert legs_of(Pieces(pieces), limits, pump)[2].tolist()[:2] == [0, 1]


def _parts_piece_by_piece(segs, lo, hi):
    """``piece_parts`` read plainly: each piece, the stretches that overlap it, clipped to it."""
    lengths = np.array([s.length_m for s in segs])
    ends = np.cumsum(lengths)
    starts = ends - lengths
    out = []
    for k in range(len(segs)):
        j = np.flatnonzero((hi > starts[k]) & (lo < ends[k]))
        a = np.maximum(lo[j], starts[k]) - starts[k]
        b = np.minimum(hi[j], ends[k]) - starts[k]
        real = b > a
        if real.any():
            out.append((k, j[real], a[real], b[real]))
    return out


def test_steps_cut_at_the_joints_for_all_pieces_at_once_are_each_pieces():
    rng = np.random.default_rng(6)
    seen = 0
    for _ in range(300):
        segs = []
        for _ in range(int(rng.integers(1, 9))):
            length = float(rng.choice([0.0, 1e-12, rng.uniform(0.0, 20.0)]))
            if rng.random() < 0.6:
                segs.append(Line((0.0, 0.0), (length, 0.0)))
            else:
                segs.append(Arc((0.0, 0.0), float(rng.uniform(1.0, 5.0)), 0.0, float(rng.uniform(-3.0, 3.0))))
        total = sum(s.length_m for s in segs)
        n = int(rng.integers(1, 40))
        at = np.linspace(0.0, total, n + 1)
        steps = np.flatnonzero(rng.random(n) < 0.6)  # some of the steps, as spray control weighs them
        lo, hi = at[steps], at[steps + 1]
        got, want = piece_parts(segs, lo, hi), _parts_piece_by_piece(segs, lo, hi)
        assert len(got) == len(want)
        for p, q in zip(got, want):
            assert p[0] == q[0] and all(np.array_equal(x, y) for x, y in zip(p[1:], q[1:]))
        seen += len(got)
    assert seen > 800  # pieces holding steps, across the 300 paths
