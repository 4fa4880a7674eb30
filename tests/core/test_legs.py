"""The pieces' table and the legs made of it (``core.legs``): each round of pump placement cuts
the table instead of the pieces, and must give what the cut pieces give, to the bit."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.core.legs import Pieces, command_cuts, cut_table, legs_of, route_legs, states_at
from gcs_planner.core.pace import PaceLimits, pump_commands, route_pace
from gcs_planner.core.route import RouteSegment
from gcs_planner.core.segments import Arc, Line, split_segment
from gcs_planner.core.spray import pump_states, stamp_pump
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
    near = [joints + d for d in (2e-10, -5e-9, 1e-9, -1e-9, 1.5e-9, -1.5e-9)]  # the nanometre's edges too
    some = np.concatenate((rng.uniform(0.0, total, 60), joints, *near))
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


def _through_joint_by_joint(pieces: list[RouteSegment], pump: list[bool]) -> list[bool]:
    """``straight_through_next`` read plainly, one joint at a time."""
    out = []
    for a, b, pa, pb in zip(pieces, pieces[1:], pump, pump[1:]):
        ok = isinstance(a.segment, Line) and isinstance(b.segment, Line) and pa == pb
        ok = ok and math.isclose(a.speed_m_s, b.speed_m_s, rel_tol=1e-9)
        if ok:
            (x0, y0), (x1, y1), (x2, y2) = a.segment.start, a.segment.end, b.segment.end
            ux, uy = x1 - x0, y1 - y0
            norm = math.hypot(ux, uy)
            ok = norm > 0 and abs((x2 - x0) * uy - (y2 - y0) * ux) < 1e-6 * norm and (x2 - x1) * ux + (y2 - y1) * uy > 0
        out.append(ok)
    return [*out, False] if pieces else []


def _legs_piece_by_piece(pieces: list[RouteSegment], limits: PaceLimits, pump: list[bool]):
    """The legs read plainly: each piece longer than a nanometre in turn, its waypoints (an arc
    at least the spacing long: the corners of its circumscribed polygon, each on the bisector of
    its share of the sweep, then its end; anything else its end), unless a line goes straight on."""
    real = [k for k, r in enumerate(pieces) if r.segment.length_m > 1e-9]
    through = _through_joint_by_joint([pieces[k] for k in real], [pump[k] for k in real])
    pts, speeds, owner = [pieces[0].segment.start] if pieces else [], [], []
    for k, skip in zip(real, through):
        if skip:
            continue
        r, seg = pieces[k], pieces[k].segment
        if isinstance(seg, Arc) and seg.length_m >= limits.min_spacing_m:
            by_tol = 2.0 * math.acos(seg.radius_m / (seg.radius_m + limits.chord_tol_m))
            by_spacing = 2.0 * math.atan(limits.min_spacing_m / (2.0 * seg.radius_m))
            n = max(1, math.ceil(abs(seg.sweep_rad) / max(by_tol, by_spacing) - 1e-9))
            step = abs(seg.sweep_rad) / n
            for i in range(n):
                ang = seg.start_angle_rad + seg.turn_sign * step * (i + 0.5)
                rr = seg.radius_m / math.cos(step / 2.0)
                pts.append((seg.center[0] + rr * math.cos(ang), seg.center[1] + rr * math.sin(ang)))
                speeds.append(r.speed_m_s)
                owner.append(k)
        pts.append(seg.end)
        speeds.append(r.speed_m_s)
        owner.append(k)
    return np.array(pts, dtype=float).reshape(-1, 2), np.array(speeds, dtype=float), np.array(owner, dtype=int)


def _random_chain(rng: np.random.Generator) -> list[RouteSegment]:
    """A path of lines (some going straight on, some turning back) and arcs (left and right,
    tight and wide, tiny sweeps and more than a turn), pieces of no length, of a tenth of a
    nanometre and of half a micrometre, kinks of 1e-4 and 1e-8 rad, speeds that change, repeat,
    or differ in their eighth or twelfth digit."""
    x, y, heading = 0.0, 0.0, float(rng.uniform(-math.pi, math.pi))
    out, speed = [], 5.0
    for _ in range(int(rng.integers(1, 30))):
        kind = rng.random()
        speed = float(rng.choice([speed, speed * (1 + 1e-12), speed * (1 + 1e-7), rng.uniform(1.0, 8.0)]))
        if kind < 0.5:
            length = float(rng.choice([0.0, 1e-10, 5e-7, 0.2, rng.uniform(0.0, 30.0)]))
            if rng.random() < 0.1:
                heading += math.pi  # back along the line
            heading += float(rng.choice([0.0, 0.0, 1e-4, 1e-8]))  # on along the line, or a kink
            seg = Line((x, y), (x + length * math.cos(heading), y + length * math.sin(heading)))
        else:
            radius = float(rng.choice([0.3, 2.0, rng.uniform(0.5, 10.0)]))
            sweep = float(rng.choice([1e-11, 0.05, rng.uniform(-7.0, 7.0)])) * (1 if rng.random() < 0.5 else -1)
            sign = 1.0 if sweep >= 0 else -1.0
            cx, cy = x - sign * radius * math.sin(heading), y + sign * radius * math.cos(heading)
            seg = Arc((cx, cy), radius, math.atan2(y - cy, x - cx), sweep)
            heading += sweep
        x, y = seg.end
        out.append(RouteSegment(seg, speed, bool(rng.random() < 0.7), "pass"))
    return out


def test_the_legs_of_a_table_are_the_legs_read_piece_by_piece():
    """Every waypoint, speed and owner of ``legs_of`` is the plain per-piece reading's (the corners
    to a nanometre, the rest to the bit), with the pieces' own pump states and with others beside
    them, under three sets of limits."""
    rng = np.random.default_rng(7)
    limits = [
        PaceLimits(4.0),
        PaceLimits(4.0, chord_tol_m=0.02, min_spacing_m=0.05),
        PaceLimits(4.0, min_spacing_m=2.0),
    ]
    arcs = 0
    for _ in range(400):
        pieces = _random_chain(rng)
        arcs += sum(isinstance(r.segment, Arc) for r in pieces)
        own = [r.pump for r in pieces]
        other = [bool(b) for b in rng.random(len(pieces)) < 0.5]
        for lim in limits:
            for pump in (None, other):
                (pts, speeds, owner) = legs_of(Pieces(pieces), lim, None if pump is None else np.array(pump))
                want_pts, want_speeds, want_owner = _legs_piece_by_piece(pieces, lim, own if pump is None else pump)
                assert np.array_equal(owner, want_owner) and np.array_equal(speeds, want_speeds)
                # (math's cos and numpy's may differ in the last bit: the corners to a nanometre)
                assert pts.shape == want_pts.shape and np.allclose(pts, want_pts, rtol=0.0, atol=1e-9)
    assert arcs > 2000


def _states_in_order(lengths: np.ndarray, commands: list[tuple[float, bool]]) -> list[bool]:
    """The pump state over each piece read plainly: at its middle, the commands taken in order up
    to the first one beyond it (off before any)."""
    out, start = [], 0.0
    for length in lengths.tolist():
        mid, state = start + length / 2, False
        for d, on in commands:
            if d > mid:
                break
            state = on
        out.append(state)
        start += length
    return out


def test_pump_states_are_the_commands_taken_in_order():
    """Commands out of order (a placement moved past the next switch) and commands on a piece's
    middle exactly."""
    rng = np.random.default_rng(9)
    for _ in range(300):
        lengths = rng.choice([0.5, 1.0, 2.0], int(rng.integers(1, 12)))
        mids = np.cumsum(lengths) - lengths / 2
        spots = np.concatenate((rng.uniform(0.0, lengths.sum(), 4), rng.choice(mids, 3)))
        commands = [(float(d), bool(rng.random() < 0.5)) for d in rng.permutation(spots)]
        assert states_at(lengths, commands) == _states_in_order(lengths, commands)


def test_command_cuts_are_each_nanometre_once_inside_the_route():
    commands = [(1.0000000001, True), (3.0, False), (0.0, True), (10.0, False)]
    assert command_cuts(10.0, commands, [1.0000000004, 3.0, 7.25]) == [1.0, 3.0, 7.25]


def test_an_arcs_length_is_its_radius_times_its_sweep():
    assert Arc((3.0, -1.0), 2.0, 0.3, -1.25).length_m == 2.5
    assert Arc((3.0, -1.0), 0.5, 1.0, 0.0).length_m == 0.0


def test_a_tuple_of_pieces_is_cut_as_a_list_is():
    pieces = (RouteSegment(Line((0.0, 0.0), (10.0, 0.0)), 5.0, True, "pass"),)
    assert [r.segment for r in stamp_pump(pieces, [(5.0, True)])] == [
        Line((0.0, 0.0), (5.0, 0.0)),
        Line((5.0, 0.0), (10.0, 0.0)),
    ]


def test_a_route_of_nothing_but_crumbs_has_its_start_and_no_leg():
    """Pieces of a nanometre or less make no leg: the legs start where the route does."""
    pieces = [RouteSegment(Line((1.0, 2.0), (1.0 + 1e-10, 2.0)), 5.0, True, "pass")]
    pts, speeds, owner = legs_of(Pieces(pieces), PaceLimits(4.0))
    assert pts.tolist() == [[1.0, 2.0]] and not len(speeds) and not len(owner)


def test_pump_commands_on_a_route_of_nothing_but_crumbs_are_the_switches():
    """No leg to fly, nothing to lead by: the commands are the switches themselves (an IndexError
    before)."""
    pieces = [RouteSegment(Line((0.0, 0.0), (1e-10, 0.0)), 3.0, True, "pass", None, 0)]
    pieces.append(RouteSegment(Line((1e-10, 0.0), (2e-10, 0.0)), 3.0, True, "pass", None, 0))
    assert pump_commands(pieces, [(0.0, 2e-10)], 0.3, PaceLimits(5.0)) == [(0.0, True), (2e-10, False)]
