"""Clearance checks: the bulk lower bound never hides a zone the exact check would find."""

import numpy as np
from shapely.geometry import box

from gcs_planner.core.clearance import ClearanceChecker, _lower_bound
from gcs_planner.core.obstacles import Zone
from gcs_planner.core.segments import Arc, Line


def _path(rng):
    """Random lines and arcs, some of them degenerate (a zero-length line)."""
    out = []
    for _ in range(6):
        if rng.uniform() < 0.5:
            a = tuple(rng.uniform(0, 40, 2))
            out.append(Line(a, a if rng.uniform() < 0.1 else tuple(rng.uniform(0, 40, 2))))
        else:
            out.append(Arc(tuple(rng.uniform(0, 40, 2)), rng.uniform(0.5, 8), rng.uniform(-3, 3), rng.uniform(-6, 6)))
    return out


def test_lower_bound_is_at_most_the_exact_distance():
    rng = np.random.default_rng(5)
    for _ in range(50):
        segs = _path(rng)
        pts = rng.uniform(-10, 50, (200, 2))
        exact = np.array([min(s.distance_to((float(x), float(y))) for s in segs) for x, y in pts])
        assert np.all(_lower_bound(segs, pts) <= exact + 1e-12)


def test_zone_violation_matches_a_check_of_every_zone():
    rng = np.random.default_rng(6)
    outcomes = set()
    for _ in range(50):
        segs = _path(rng)
        zones = [Zone(f"Z{i}", tuple(rng.uniform(0, 40, 2)), float(rng.uniform(0.2, 1.5))) for i in range(6)]
        got = ClearanceChecker(zones, box(-100, -100, 100, 100)).zone_violation(segs)
        want = next(
            (
                (i, d - z.radius_m)
                for i, z in enumerate(zones)
                if (d := min(s.distance_to(z.center) for s in segs)) < z.radius_m - 1e-9
            ),
            None,
        )
        assert (got.zone_index, got.clearance_m) == want if want else got is None
        outcomes.add(got is None)
    assert outcomes == {True, False}, "paths that enter a zone and paths that clear them all"


def test_zones_on_the_clearance_border_are_decided_by_the_exact_distance():
    """Zones whose radius puts the path a picometre inside or outside the border: the bulk filter
    keeps every one the path enters, and the exact distance decides, as a check of each zone
    alone does (a filter that drops zones 1e-11 m inside the border fails)."""
    rng = np.random.default_rng(8)
    for _ in range(30):
        segs = _path(rng)
        centres = [tuple(map(float, rng.uniform(0, 40, 2))) for _ in range(6)]
        dist = [min(s.distance_to(c) for s in segs) for c in centres]
        zones = [
            Zone(f"Z{i}", c, d + 1e-9 + (1e-12 if i % 2 else -1e-12)) for i, (c, d) in enumerate(zip(centres, dist))
        ]
        for k, z in enumerate(zones):  # each one's own verdict, from the exact distance alone
            assert (ClearanceChecker([z], box(-100, -100, 100, 100)).zone_violation(segs) is not None) == bool(k % 2)
        for k in range(1, len(zones), 2):  # each entered zone found behind one that is not, in bulk
            got = ClearanceChecker(zones[k - 1 :], box(-100, -100, 100, 100)).zone_violation(segs)
            assert got is not None and got.zone_index == 1


def test_pieces_said_to_meet_no_zone_enter_none():
    """``may_meet_zones`` leaves out only pieces with no zone centre near them: every piece it
    leaves out clears every zone, every piece that enters one is kept, and many are left out."""
    rng = np.random.default_rng(7)
    kept = left_out = 0
    for _ in range(30):
        segs = _path(rng) + _path(rng)
        zones = [Zone(f"Z{i}", tuple(rng.uniform(0, 40, 2)), float(rng.uniform(0.2, 3.0))) for i in range(4)]
        checker = ClearanceChecker(zones, box(-100, -100, 100, 100))
        near = checker.may_meet_zones(segs)
        for seg, may in zip(segs, near.tolist()):
            entered = any(seg.distance_to(z.center) < z.radius_m - 1e-9 for z in zones)
            assert may or not entered
            kept, left_out = kept + may, left_out + (not may)
        assert checker.may_meet_zones([]).tolist() == []
    assert kept and left_out > 50
    assert ClearanceChecker([], box(0, 0, 1, 1)).may_meet_zones(segs).tolist() == [False] * len(segs)
