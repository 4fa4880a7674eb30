"""The geofence: within the autopilot's limits, never breached by the route, nothing dropped silently."""

import math

import numpy as np
from shapely.geometry import LineString, Point, Polygon

from gcs_planner.core.obstacles import Zone
from gcs_planner.mission.fence import plan_fence


def _zones(n, seed=2):
    rng = np.random.default_rng(seed)
    return tuple(Zone(f"Z{i}", (float(rng.uniform(0, 200)), float(rng.uniform(0, 200))), 1.0) for i in range(n))


def test_inclusion_polygon_contains_the_flight_area_within_the_vertex_limit():
    area = Point(50, 50).buffer(60)  # a round flight area: 64 vertices
    fence = plan_fence(area, [], (), np.empty((0, 2)), fence_capacity=70, max_circles=42, max_vertices=20)
    assert len(fence.inclusion) <= 20
    assert Polygon(fence.inclusion).contains(area)


def test_too_many_zones_are_merged_without_covering_the_route():
    zones = _zones(60)
    route = np.array([[0.0, 100.0], [200.0, 100.0]])  # a line the merged circles must stay off
    area = Polygon([(-10, -10), (210, -10), (210, 210), (-10, 210)])
    fence = plan_fence(area, [], zones, route, fence_capacity=70, max_circles=42, max_vertices=69)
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
    fence = plan_fence(area, [], zones, route, fence_capacity=10, max_circles=42, max_vertices=69)
    assert len(fence.circles) == 10 - len(fence.inclusion)
    assert len(fence.left_out) == 10 - len(fence.circles)
