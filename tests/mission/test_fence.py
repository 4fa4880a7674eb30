"""The geofence: within the autopilot's limits, never breached by the route, nothing dropped silently."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

from gcs_planner.core.obstacles import Zone
from gcs_planner.mission.fence import plan_fence
from gcs_planner.mission.fence_circles import FenceCircle, RouteReach, merge_circles


def _zones(n, seed=2):
    rng = np.random.default_rng(seed)
    return tuple(Zone(f"Z{i}", (float(rng.uniform(0, 200)), float(rng.uniform(0, 200))), 1.0) for i in range(n))


def test_inclusion_polygon_contains_the_flight_area_within_the_vertex_limit():
    area = Point(50, 50).buffer(60)  # a round flight area: 64 vertices
    fence = plan_fence(area, (), np.empty((0, 2)), fence_capacity=70, max_circles=42, max_vertices=20)
    assert len(fence.inclusion) <= 20
    assert Polygon(fence.inclusion).contains(area)


def test_too_many_zones_are_merged_without_covering_the_route():
    zones = _zones(60)
    route = np.array([[0.0, 100.0], [200.0, 100.0]])  # a line the merged circles must stay off
    area = Polygon([(-10, -10), (210, -10), (210, 210), (-10, 210)])
    fence = plan_fence(area, zones, route, fence_capacity=70, max_circles=42, max_vertices=69)
    assert fence.item_count <= 70 and len(fence.circles) <= 42
    covered = {n for c in fence.circles for n in c.zones} | set(fence.left_out)
    assert covered == {z.name for z in zones}, "every zone is in the fence or named as left out"
    line = LineString(route)
    for c in fence.circles:
        assert line.distance(Point(c.center)) >= c.radius_m or len(c.zones) == 1
        for name in c.zones:
            z = next(z for z in zones if z.name == name)
            assert math.dist(z.center, c.center) + z.radius_m <= c.radius_m + 1e-9


def test_zones_that_cannot_be_merged_are_named():
    # zones straddling the route: any merge would cover it, so some must be left out, by name
    zones = tuple(Zone(f"P{i}", (10.0 * i, 0.0), 1.0) for i in range(10))
    route = np.array([[-5.0, 2.0], [100.0, 2.0]])
    area = Polygon([(-20, -20), (120, -20), (120, 20), (-20, 20)])
    fence = plan_fence(area, zones, route, fence_capacity=10, max_circles=42, max_vertices=69)
    assert len(fence.circles) == 10 - len(fence.inclusion)
    assert len(fence.left_out) == 10 - len(fence.circles)


def _merge_by_scan(zones, route_xy, budget):
    """The plain rule, pair by pair: merge the smallest covering circle clear of the route."""
    from gcs_planner.mission.fence_circles import _cover

    circles = [FenceCircle(z.center, z.radius_m, (z.name,)) for z in zones]
    line = LineString(route_xy)
    while len(circles) > budget:
        best = None
        for i in range(len(circles)):
            for j in range(i + 1, len(circles)):
                m = _cover(circles[i], circles[j])
                if (best is None or m.radius_m < best[0].radius_m) and line.distance(Point(m.center)) >= m.radius_m:
                    best = (m, i, j)
        if best is None:
            break
        m, i, j = best
        circles = [c for k, c in enumerate(circles) if k not in (i, j)] + [m]
    return circles


def test_merging_picks_the_same_circles_as_a_scan_of_every_pair():
    rng = np.random.default_rng(7)
    zones = tuple(
        Zone(f"Z{i}", (float(rng.uniform(0, 120)), float(rng.uniform(0, 120))), float(rng.uniform(0.5, 3.0)))
        for i in range(40)
    )
    route = np.array([[0.0, 30.0], [120.0, 30.0], [120.0, 90.0], [0.0, 90.0]])
    want = _merge_by_scan(zones, route, 12)
    got = merge_circles([FenceCircle(z.center, z.radius_m, (z.name,)) for z in zones], route, 12)
    assert 12 < len(want) < 40, "some pairs merge, others cannot: the route is in the way"
    assert [(c.zones, c.radius_m) for c in got] == [(c.zones, pytest.approx(c.radius_m, abs=1e-12)) for c in want]


def _dense(corners, step_m=0.05):
    """A polyline through ``corners`` sampled every ``step_m``, as a route's points are."""
    pts = [
        np.linspace(a, b, max(2, int(math.dist(a, b) / step_m)), endpoint=False) for a, b in zip(corners, corners[1:])
    ]
    return np.vstack([*pts, [corners[-1]]])


def test_vertex_grid_claims_a_vertex_only_where_one_lies_within_the_radius():
    from gcs_planner.mission.fence_circles import _VertexGrid

    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 50, (400, 2))
    grid = _VertexGrid(xy)
    centre = rng.uniform(-10, 60, (3000, 2))
    radius = rng.uniform(0.01, 8.0, 3000)
    nearest = np.min(np.hypot(*(centre[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)), axis=1)
    held = grid.holds_vertex(centre, radius)
    assert not np.any(held & (nearest > radius)), "a claimed vertex is always truly within the radius"
    assert held.sum() > 0.5 * (nearest < 0.5 * radius).sum(), "and most circles well around a vertex are caught"


def test_merging_along_a_densely_sampled_route_matches_the_scan():
    rng = np.random.default_rng(11)
    zones = tuple(
        Zone(f"Z{i}", (float(rng.uniform(0, 120)), float(rng.uniform(0, 120))), float(rng.uniform(0.5, 3.0)))
        for i in range(40)
    )
    route = _dense([(0.0, 30.0), (120.0, 30.0), (120.0, 90.0), (0.0, 90.0)])
    want = _merge_by_scan(zones, route, 12)
    got = merge_circles([FenceCircle(z.center, z.radius_m, (z.name,)) for z in zones], route, 12)
    assert 12 < len(want) < 40
    assert [(c.zones, c.radius_m) for c in got] == [(c.zones, pytest.approx(c.radius_m, abs=1e-12)) for c in want]


def _lawnmower(x0, x1, y0, y1, spacing):
    """A route sweeping the box x0-x1 by y0-y1 in passes ``spacing`` apart, densely sampled."""
    corners = []
    for k, x in enumerate(np.arange(x0, x1 + 1e-9, spacing)):
        corners += [(float(x), y0), (float(x), y1)] if k % 2 == 0 else [(float(x), y1), (float(x), y0)]
    return _dense(corners, 0.5)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_route_reach_is_never_below_the_distance_to_the_route(seed):
    rng = np.random.default_rng(seed)
    route = _lawnmower(0.0, 80.0, 0.0, 60.0, float(rng.uniform(3.0, 9.0)))
    lo, hi = np.array([-20.0, -10.0]), np.array([110.0, 70.0])  # beyond the swept box too
    reach = RouteReach(route, lo, hi, max_points=400)
    pts = rng.uniform(lo, hi, (20_000, 2))
    dist = shapely.distance(shapely.points(pts), LineString(route))
    at = reach.at(pts)
    assert np.all(dist <= at) and dist.max() <= reach.most
    assert np.all(at <= dist + reach.g * math.sqrt(2.0)), "and not far above it"
    assert reach.most <= dist.max() + 2.5 * reach.g  # (its grid reaches up to g beyond the box)


def test_the_route_reach_holds_where_the_farthest_point_lies_between_its_grid_points():
    # two passes 42 m apart: the farthest points of the box between them are 21 m from both,
    # and the grid (4 m apart) has none there
    route = np.array([[-1000.0, 0.0], [1000.0, 0.0], [1000.0, 42.0], [-1000.0, 42.0]])
    reach = RouteReach(route, np.array([0.0, 0.0]), np.array([100.0, 40.0]), max_points=250)
    assert reach.g == pytest.approx(4.0)
    assert reach.most >= 21.0 and reach.at(np.array([[37.0, 21.0]]))[0] >= 21.0


@pytest.mark.parametrize("seed", [5, 6])
def test_merging_among_many_zones_on_a_swept_field_matches_the_scan_from_few_candidates(seed, monkeypatch):
    """Zones over a field the route sweeps every 4 m (no pair there can merge: any covering
    circle holds a pass) and over a strip it leaves unswept (they merge there): the merge looks
    at a few pairs per zone, not every pair, and picks what the scan of every pair picks (the
    candidates sought however few the pairs, as they are beyond ``_ALL_PAIRS``)."""
    from gcs_planner.mission import fence_circles

    monkeypatch.setattr(fence_circles, "_ALL_PAIRS", 0)
    rng = np.random.default_rng(seed)
    swept = [(float(rng.uniform(0, 100)), float(rng.uniform(0, 100))) for _ in range(36)]
    unswept = [(float(rng.uniform(0, 100)), float(rng.uniform(112, 140))) for _ in range(24)]
    zones = tuple(Zone(f"Z{i}", c, float(rng.uniform(0.3, 1.0))) for i, c in enumerate(swept + unswept))
    route = _lawnmower(0.0, 100.0, 0.0, 104.0, 4.0)
    circles = [FenceCircle(z.center, z.radius_m, (z.name,)) for z in zones]
    i, _ = fence_circles._candidate_pairs(
        np.array([c.center for c in circles]), np.array([c.radius_m for c in circles]), route
    )
    assert len(i) < 0.5 * len(zones) * (len(zones) - 1) / 2
    want = _merge_by_scan(zones, route, 42)
    got = merge_circles(circles, route, 42)
    assert 42 <= len(want) < 60, "the unswept strip's zones merge"
    assert [(c.zones, c.radius_m) for c in got] == [(c.zones, pytest.approx(c.radius_m, abs=1e-12)) for c in want]


def test_a_few_circles_have_every_pair_as_a_candidate():
    from gcs_planner.mission import fence_circles

    rng = np.random.default_rng(4)
    xy, r = rng.uniform(0, 100, (300, 2)), rng.uniform(0.3, 1.0, 300)  # 44,850 pairs: no grid for them
    i, j = fence_circles._candidate_pairs(xy, r, _lawnmower(0.0, 100.0, 0.0, 100.0, 4.0))
    assert len(i) == 300 * 299 // 2 and np.all(i < j)


def _merge_by_vectorised_scan(circles, route_xy, budget):
    """``_merge_by_scan`` with each round's distances in one call: for dozens of merges."""
    from gcs_planner.mission.fence_circles import _cover

    line = LineString(route_xy)
    while len(circles) > budget:
        pairs = [(i, j) for i in range(len(circles)) for j in range(i + 1, len(circles))]
        covers = [_cover(circles[i], circles[j]) for i, j in pairs]
        radius = np.array([m.radius_m for m in covers])
        clear = shapely.distance(line, shapely.points([m.center for m in covers])) >= radius
        if not clear.any():
            break
        k = int(np.flatnonzero(clear)[np.argmin(radius[clear])])  # the first of the smallest
        i, j = pairs[k]
        circles = [c for n, c in enumerate(circles) if n not in (i, j)] + [covers[k]]
    return circles


def test_a_cluster_the_route_keeps_away_from_merges_as_the_scan_merges_it():
    """Zones in a block the route rings and crosses once: merged circles merge again, and many
    of their pairs' covering circles meet the route and are passed over."""
    rng = np.random.default_rng(12)
    circles = [
        FenceCircle((float(x), float(y)), float(r), (f"Z{k}",))
        for k, (x, y, r) in enumerate(zip(rng.uniform(0, 60, 70), rng.uniform(0, 60, 70), rng.uniform(0.3, 2.0, 70)))
    ]
    ring = [(-8.0, 30.0), (-8.0, 68.0), (68.0, 68.0), (68.0, -8.0), (-8.0, -8.0), (-8.0, 30.0)]
    route = _dense([*ring, (68.0, 30.0)], 0.5)  # round the block, then across it
    want = _merge_by_vectorised_scan(circles, route, 3)
    got = merge_circles(circles, route, 3)
    assert 3 < len(want) < 20, "the block merges down to a few circles either side of the crossing"
    assert [(c.zones, c.radius_m) for c in got] == [(c.zones, pytest.approx(c.radius_m, abs=1e-12)) for c in want]


@pytest.mark.parametrize(("gap_m", "merges"), [(0.0, True), (1e-10, False), (2e-9, False)])
def test_a_covering_circle_may_touch_the_route_but_not_cross_it(gap_m, merges):
    """Two zones whose covering circle (centre (5, 0), radius 6) meets a route along y = 6 - gap:
    touching is clear, crossing by a tenth of a nanometre is not (the exact distance decides)."""
    circles = [FenceCircle((0.0, 0.0), 1.0, ("A",)), FenceCircle((10.0, 0.0), 1.0, ("B",))]
    route = np.array([[-20.0, 6.0 - gap_m], [30.0, 6.0 - gap_m]])
    got = merge_circles(circles, route, 1)
    assert (len(got) == 1) is merges


@pytest.mark.parametrize("seed", range(4))
def test_clear_of_the_route_is_the_exact_distance_to_the_last_bit(seed):
    """At a radius one ulp either side of the exact distance, and at it: the prepared route's
    distance tests may differ from the exact distance in the last bit, the answer may not."""
    from gcs_planner.mission.fence_circles import _clear_of, _VertexGrid

    rng = np.random.default_rng(seed)
    route_xy = np.cumsum(rng.normal(0.0, 5.0, (400, 2)), axis=0)
    route = LineString(route_xy)
    shapely.prepare(route)
    centre = rng.uniform(route_xy.min(axis=0) - 20, route_xy.max(axis=0) + 20, (3000, 2))
    d = shapely.distance(route, shapely.points(centre))
    for radius in (np.nextafter(d, -np.inf), d, np.nextafter(d, np.inf)):
        assert np.array_equal(_clear_of(route, _VertexGrid(route_xy), centre, radius), d >= radius)


@pytest.mark.parametrize("all_pairs", [50_000, 0])
@pytest.mark.parametrize("kind", ["grid", "nested"])
def test_merging_ties_picks_what_the_scan_picks(kind, all_pairs, monkeypatch):
    """Zones on an integer grid with equal radii (many covering circles of the same radius), or
    circles inside others: the first of equals is the scan's, however the pairs are found."""
    from gcs_planner.mission import fence_circles

    monkeypatch.setattr(fence_circles, "_ALL_PAIRS", all_pairs)
    rng = np.random.default_rng(21)
    if kind == "grid":
        centres = [(float(x), float(y)) for x in range(0, 40, 5) for y in range(0, 30, 5)]
        radii = [1.0] * len(centres)
    else:
        base = rng.uniform(0, 60, (16, 2))
        centres = [tuple(map(float, p + rng.normal(0, 0.3, 2))) for p in base for _ in range(3)]
        radii = [float(r) for _ in base for r in (2.5, 0.5, 1.0)]
    circles = [FenceCircle(c, r, (f"Z{k}",)) for k, (c, r) in enumerate(zip(centres, radii))]
    route = _dense([(-5.0, 12.5), (70.0, 12.5), (70.0, 40.0)], 0.5)
    want = _merge_by_vectorised_scan(circles, route, 4)
    got = merge_circles(circles, route, 4)
    assert len(want) < len(circles)
    assert [(c.zones, c.radius_m) for c in got] == [(c.zones, c.radius_m) for c in want]


def test_a_clear_pair_farther_apart_than_the_routes_reach_is_merged(monkeypatch):
    """Two zones 120 m apart whose covering circle's centre is 100 m from a short route, the
    farthest either centre is from it about 117 m: the pair is found however far apart."""
    from gcs_planner.mission import fence_circles

    monkeypatch.setattr(fence_circles, "_ALL_PAIRS", 0)
    circles = [FenceCircle((100.0, -60.0), 0.5, ("A",)), FenceCircle((100.0, 60.0), 0.5, ("B",))]
    route = np.array([[0.0, -1.0], [0.0, 1.0]])
    got = merge_circles(circles, route, 1)
    assert [(c.zones, c.center, c.radius_m) for c in got] == [(("A", "B"), (100.0, 0.0), 60.5)]


@pytest.mark.parametrize("way", ["dist", "hypot"])
def test_a_merged_circles_pair_ties_with_a_zone_pair_as_in_the_scan(way):
    """A and B merge; the merged circle's pair with K then has the radius of the pair P-Q when
    the distance is taken by ``math.dist``, an ulp more by ``np.hypot``: one way for all (the
    sort's and ``_cover``'s), so the merge picks what the scan of the circles it makes picks.
    With P-Q as far apart as ``np.hypot`` has K from m, the two tie: the first in the scan's order."""
    import math

    from gcs_planner.mission.fence_circles import _cover

    a, b = FenceCircle((0.0, 0.0), 1.0, ("A",)), FenceCircle((2.0, 0.0), 1.0, ("B",))
    m = _cover(a, b)
    rng = np.random.default_rng(1)
    for _ in range(100_000):  # a K whose distance from m differs in the last bit between the two ways
        k = (float(rng.uniform(60, 90)), float(rng.uniform(60, 90)))
        dist, hypot = math.dist(k, m.center), float(np.hypot(k[0] - m.center[0], k[1] - m.center[1]))
        if (hypot + 4.0) / 2 > (dist + 4.0) / 2:
            break
    other = dist if way == "dist" else hypot  # P-Q as far apart as K is from m, one way or the other
    circles = [a, b, FenceCircle(k, 2.0, ("K",)), FenceCircle((0.0, 1000.0), 2.0, ("P",))]
    circles.append(FenceCircle((other, 1000.0), 2.0, ("Q",)))
    route = np.array([[-500.0, -5000.0], [500.0, -5000.0]])
    want = _merge_by_vectorised_scan(circles, route, 3)
    assert [c.zones for c in merge_circles(circles, route, 3)] == [c.zones for c in want]
