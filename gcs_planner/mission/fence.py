"""Geofence and rally items: the flight area to stay in, the zones and holes to stay out of."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import LineString, Point, Polygon

from ..core.obstacles import Zone
from ..geo import LocalFrame
from .items import Cmd, Frame, MissionItem, MissionType, item

__all__ = ["FenceCircle", "FencePlan", "plan_fence", "fence_items", "rally_items"]


@dataclass(frozen=True, slots=True)
class FenceCircle:
    """An exclusion circle (local metres) and the zones it stands for."""

    center: tuple[float, float]
    radius_m: float
    zones: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class FencePlan:
    """What goes into the fence, in local metres, and which zones did not fit into it."""

    inclusion: tuple[tuple[float, float], ...]
    exclusions: tuple[tuple[tuple[float, float], ...], ...]  # holes: no-fly polygons
    circles: tuple[FenceCircle, ...]
    left_out: tuple[str, ...]  # zones guarded only by the mission's own clearance

    @property
    def item_count(self) -> int:
        return len(self.inclusion) + sum(len(p) for p in self.exclusions) + len(self.circles)


def _outer_polygon(area: Polygon, max_vertices: int) -> tuple[tuple[float, float], ...]:
    """A polygon containing ``area`` with at most ``max_vertices`` corners (simplified outwards)."""
    tol = 0.05
    while True:
        simple = area.simplify(tol).buffer(tol, join_style="mitre", mitre_limit=10.0).simplify(tol / 10)
        if isinstance(simple, Polygon) and simple.contains(area) and len(simple.exterior.coords) - 1 <= max_vertices:
            return tuple((float(x), float(y)) for x, y in list(simple.exterior.coords)[:-1])
        tol *= 1.5
        if tol > 1e4:
            hull = area.convex_hull.envelope
            return tuple((float(x), float(y)) for x, y in list(hull.exterior.coords)[:-1])


def plan_fence(
    flight_area: Polygon,
    holes: list[Polygon],
    zones: tuple[Zone, ...],
    route_xy: np.ndarray,
    *,
    fence_capacity: int,
    max_circles: int,
    max_vertices: int,
) -> FencePlan:
    """The fence for a route: inclusion polygon, hole polygons, one exclusion circle per zone.

    When there are more zones than circles allowed (or than items left), the two zones whose
    covering circle is smallest are merged, as long as that circle stays clear of the route (a
    fence the route itself would breach is worse than none); zones that still do not fit are
    named in ``left_out``, never dropped silently.
    """
    inclusion = _outer_polygon(flight_area, max_vertices)
    exclusions = tuple(_outer_polygon(h, max_vertices) for h in holes)
    budget = min(max_circles, fence_capacity - len(inclusion) - sum(len(p) for p in exclusions))
    circles = [FenceCircle(z.center, z.radius_m, (z.name,)) for z in zones]
    route = LineString(route_xy) if len(route_xy) > 1 else None
    while len(circles) > max(budget, 0):
        best = None
        for i in range(len(circles)):
            for j in range(i + 1, len(circles)):
                merged = _cover(circles[i], circles[j])
                if best is None or merged.radius_m < best[0].radius_m:
                    if route is None or route.distance(Point(merged.center)) >= merged.radius_m:
                        best = (merged, i, j)
        if best is None:
            break
        merged, i, j = best
        circles = [c for k, c in enumerate(circles) if k not in (i, j)] + [merged]
    left_out: list[str] = []
    if len(circles) > max(budget, 0):
        circles.sort(key=lambda c: -c.radius_m)  # keep the biggest hazards in the fence
        for c in circles[max(budget, 0) :]:
            left_out += list(c.zones)
        circles = circles[: max(budget, 0)]
    return FencePlan(inclusion, exclusions, tuple(circles), tuple(sorted(left_out)))


def _cover(a: FenceCircle, b: FenceCircle) -> FenceCircle:
    """The smallest circle containing both."""
    d = math.dist(a.center, b.center)
    if d + b.radius_m <= a.radius_m:
        return FenceCircle(a.center, a.radius_m, a.zones + b.zones)
    if d + a.radius_m <= b.radius_m:
        return FenceCircle(b.center, b.radius_m, a.zones + b.zones)
    r = (d + a.radius_m + b.radius_m) / 2.0
    t = (r - a.radius_m) / d
    c = (a.center[0] + t * (b.center[0] - a.center[0]), a.center[1] + t * (b.center[1] - a.center[1]))
    return FenceCircle(c, r, a.zones + b.zones)


def fence_items(fence: FencePlan, frame: LocalFrame) -> list[MissionItem]:
    """Fence items: polygon vertices (inclusion, then holes), then exclusion circles; frame GLOBAL."""
    out: list[MissionItem] = []
    for poly, command in [(fence.inclusion, Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION)] + [
        (h, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION) for h in fence.exclusions
    ]:
        for lat, lon in frame.to_geo(np.array(poly)):
            out.append(
                item(
                    len(out),
                    command,
                    frame=Frame.GLOBAL,
                    params=(float(len(poly)), 0.0, 0.0, 0.0),
                    x=round(lat * 1e7),
                    y=round(lon * 1e7),
                    mission_type=MissionType.FENCE,
                )
            )
    for c in fence.circles:
        lat, lon = frame.to_geo(np.array([c.center]))[0]
        out.append(
            item(
                len(out),
                Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
                frame=Frame.GLOBAL,
                params=(c.radius_m, 0.0, 0.0, 0.0),
                x=round(lat * 1e7),
                y=round(lon * 1e7),
                mission_type=MissionType.FENCE,
            )
        )
    return _first_current(out)


def rally_items(points: list[tuple[float, float]], altitude_m: float, frame: LocalFrame) -> list[MissionItem]:
    """Rally points (local metres) at ``altitude_m`` above home."""
    out = [
        item(
            k, Cmd.NAV_RALLY_POINT, x=round(lat * 1e7), y=round(lon * 1e7), z=altitude_m, mission_type=MissionType.RALLY
        )
        for k, (lat, lon) in enumerate(frame.to_geo(np.array(points)))
    ]
    return _first_current(out)


def _first_current(items: list[MissionItem]) -> list[MissionItem]:
    return [replace(items[0], current=1), *items[1:]] if items else items
