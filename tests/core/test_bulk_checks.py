"""Bulk versions of per-piece checks give exactly the per-piece answers."""

import math

import numpy as np

from gcs_planner.core.clearance import ClearanceChecker
from gcs_planner.core.segments import Arc, Line, sample_path, samples_of
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS


def test_pieces_leaving_area_is_leaves_area_piece_by_piece():
    stages = Stages(load_mission(MISSIONS / "farmyard.toml"))
    p = stages.problem
    checker = ClearanceChecker(p.zones, p.flight_area)
    segs = [r.segment for r in stages.route().segments]
    # and pieces around the flight area's boundary, some poking out
    rng = np.random.default_rng(5)
    x0, y0, x1, y1 = p.flight_area.bounds
    for _ in range(200):
        a = (rng.uniform(x0 - 5, x1 + 5), rng.uniform(y0 - 5, y1 + 5))
        if rng.random() < 0.5:
            segs.append(Line(a, (a[0] + rng.uniform(-20, 20), a[1] + rng.uniform(-20, 20))))
        else:
            segs.append(Arc(a, rng.uniform(1.0, 10.0), rng.uniform(-math.pi, math.pi), rng.uniform(-4.0, 4.0)))
    want = [i for i, seg in enumerate(segs) if checker.leaves_area([seg])]
    assert 10 < len(want) < len(segs)
    assert checker.pieces_leaving_area(segs) == want


def test_samples_of_is_each_pieces_own_sample_to_the_bit():
    """A route's pieces and random lines and arcs (tight ones whose step is a half turn, whole
    circles, tiny and zero sweeps): the points of every piece's ``sample`` in order, then the end."""
    segs = [r.segment for r in Stages(load_mission(MISSIONS / "farmyard.toml")).route().segments]
    rng = np.random.default_rng(8)
    for _ in range(300):
        a = (rng.uniform(-50, 50), rng.uniform(-50, 50))
        if rng.random() < 0.3:
            segs.append(Line(a, (a[0] + rng.uniform(-20, 20), a[1] + rng.uniform(-20, 20))))
        else:
            sweep = rng.choice([rng.uniform(-7.0, 7.0), 2 * math.pi, -1e-7, 0.0])
            segs.append(Arc(a, rng.choice([rng.uniform(0.01, 0.2), rng.uniform(1.0, 30.0)]), rng.uniform(-4, 4), sweep))
    for tol in (1e-3, 0.05, 0.5):
        lines, arcs = [s for s in segs if isinstance(s, Line)], [s for s in segs if isinstance(s, Arc)]
        for part in (segs, segs[-1:], lines, arcs):
            own = [seg.sample(tol) for seg in part]
            xy, count = samples_of(part, tol)
            assert np.array_equal(xy, np.vstack([*own, [part[-1].end]]))
            assert count.tolist() == [len(p) for p in own] and (count >= 1).all()  # each piece its start
            assert np.array_equal(sample_path(part, tol), xy)
    xy, count = samples_of([], 0.05)
    assert xy.shape == (0, 2) and len(count) == 0


def test_zone_shapes_are_each_zones_own_polygon_to_the_bit():
    """Circles drawn in one buffer call and outlines as they are: the polygons ``Point.buffer``
    and ``Polygon`` give, vertex for vertex, at any count of segments a quarter."""
    import shapely
    from shapely.geometry import Point, Polygon

    from gcs_planner.core.obstacles import Zone, zone_shape, zone_shapes

    rng = np.random.default_rng(3)
    rows = rng.uniform(0.01, 90, (50, 3)).tolist()
    zones = [Zone(f"z{i}", (x, y), r) for i, (x, y, r) in enumerate(rows)]
    zones.insert(7, Zone("shed", (1.0, 1.0), 2.0, outline=((0.0, 0.0), (3.0, 0.0), (2.0, 2.0))))
    for quad_segs in (8, 16, 32):
        own = [Polygon(z.outline) if z.outline else Point(z.center).buffer(z.radius_m, quad_segs) for z in zones]
        assert [shapely.to_wkb(s) for s in zone_shapes(zones, quad_segs)] == [shapely.to_wkb(s) for s in own]
        assert shapely.to_wkb(zone_shape(zones[3], quad_segs)) == shapely.to_wkb(own[3])
    assert len(zone_shapes([])) == 0
