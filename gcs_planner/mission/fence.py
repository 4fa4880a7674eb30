"""Geofence and rally items: the flight area to stay in, the zones and holes to stay out of."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from ..core.obstacles import Zone, zone_shapes
from ..geo import LocalFrame
from .fence_circles import FenceCircle, merge_circles
from .items import Cmd, Frame, MissionItem, MissionType, item

__all__ = [
    "FENCE_TOLERANCE_M",
    "RISK",
    "FenceCircle",
    "FencePolygon",
    "FencePlan",
    "plan_fence",
    "fence_items",
    "rally_items",
]


FENCE_TOLERANCE_M = 2.0  # how far the inclusion fence may lie beyond the flight area, by default

# risk of a zone left out of the fence: its keep-out area over (1 + its distance from the route):
# a big zone the route passes close to is the worst to guard by the mission's own clearance only
RISK = "keep-out area m^2 / (1 + distance from the route m)"
_NEAR_MARGIN_M = 1e-6  # rounding room in the search for a zone's nearest route segment (more is harmless)


@dataclass(frozen=True, slots=True)
class FencePolygon:
    """An exclusion polygon (local metres, open ring) and the zone it stands for."""

    vertices: tuple[tuple[float, float], ...]
    zone: str


@dataclass(frozen=True, slots=True)
class FencePlan:
    """What goes into the fence, in local metres, and which zones did not fit into it.

    ``inclusion_beyond_m`` is how far the inclusion polygon reaches beyond the flight area at most
    (measured; within the tolerance its simplification used); ``left_out`` is ordered by risk
    (``RISK``), highest first.
    """

    inclusion: tuple[tuple[float, float], ...]
    exclusions: tuple[FencePolygon, ...]  # zones with an outline (holes too), or circles once those ran out
    circles: tuple[FenceCircle, ...]
    left_out: tuple[str, ...]  # zones guarded only by the mission's own clearance, biggest risk first
    inclusion_beyond_m: float = 0.0

    @property
    def item_count(self) -> int:
        return len(self.inclusion) + sum(len(p.vertices) for p in self.exclusions) + len(self.circles)

    @property
    def fenced(self) -> tuple[str, ...]:
        """Every zone in the fence, each once."""
        return tuple(n for c in self.circles for n in c.zones) + tuple(p.zone for p in self.exclusions)


def _ring(poly: Polygon) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in list(poly.exterior.coords)[:-1])


def _outward(area: Polygon, tol_m: float) -> Polygon | None:
    """``area`` with fewer corners, containing it, its boundary within about ``tol_m`` outside."""
    s = tol_m / 2.0
    simple = area.simplify(s).buffer(s, join_style="mitre", mitre_limit=2.0).simplify(s / 10.0)
    if not isinstance(simple, Polygon) or not simple.contains(area):
        return None
    return Polygon(simple.exterior)


def _beyond(outer: Polygon, inner: Polygon, step_m: float) -> float:
    """How far ``outer``'s boundary reaches beyond ``inner`` at most: the largest distance at points
    every ``step_m`` along it, plus ``step_m / 2`` (a distance changes no faster than the point moves)."""
    pts = shapely.get_coordinates(shapely.segmentize(outer.exterior, step_m))
    return float(shapely.distance(shapely.points(pts), inner.exterior).max()) + step_m / 2.0


@functools.lru_cache(maxsize=16)  # every sortie of a job has the same flight area: found once
def _inclusion(area: Polygon, max_vertices: int, tol_m: float) -> tuple[Polygon, float]:
    """A polygon with few corners (at most ``max_vertices``) that contains ``area`` and reaches at
    most ``tol_m`` beyond it; when none within ``tol_m`` has few enough corners, the one within the
    smallest tolerance that has. Returns it and how far it reaches beyond (an upper bound).

    Simplification tolerances are tried from coarse (fewest corners) to fine, the first within
    ``tol_m`` kept; then coarser ones when that still has too many corners.
    """
    step = max(tol_m / 5.0, area.exterior.length / 20_000)  # at most ~20,000 samples per candidate

    def candidate(t: float, within: float = math.inf) -> tuple[int, float, Polygon] | None:
        cand = _outward(area, t)
        if cand is None or len(cand.exterior.coords) - 1 > max_vertices:
            return None
        # its corners are among the samples: one beyond ``within`` rules it out without the rest
        corners = shapely.points(shapely.get_coordinates(cand.exterior))
        if float(shapely.distance(corners, area.exterior).max()) + step / 2.0 > within:
            return len(cand.exterior.coords) - 1, math.inf, cand
        return len(cand.exterior.coords) - 1, _beyond(cand, area, step), cand

    for f in (1.6, 1.25, 1.0, 0.75, 0.5, 0.3, 0.15):
        c = candidate(tol_m * f, tol_m)
        if c is not None and c[1] <= tol_m:
            return c[2], c[1]
    t = 1.6 * tol_m
    while t < 1e4:  # too many corners within the tolerance: coarser, beyond it
        t *= 1.5
        c = candidate(t)
        if c is not None:
            return c[2], c[1]
    poly = Polygon(area.envelope.exterior)
    return poly, _beyond(poly, area, step)


def _clear(route: LineString | None, geom: BaseGeometry) -> bool:
    """The route does not enter ``geom`` (touching its boundary, within 1 mm, is allowed)."""
    if route is None:
        return True
    inner = geom.buffer(-1e-3)
    return inner.is_empty or not route.intersects(inner)


@dataclass(frozen=True, slots=True)
class _Entry:
    """One way to fence one zone (or a merged group): a circle or a polygon, and its risk."""

    risk: float
    circle: FenceCircle | None = None
    polygon: FencePolygon | None = None

    @property
    def items(self) -> int:
        return 1 if self.polygon is None else len(self.polygon.vertices)

    @property
    def zones(self) -> tuple[str, ...]:
        return self.circle.zones if self.circle is not None else (self.polygon.zone,) if self.polygon else ()


def _zone_entry(
    z: Zone, route: LineString | None, risk: float, max_vertices: int, tol_m: float, inner_m: float
) -> _Entry | None:
    """The cheapest fence for one zone that the route does not enter; None if none fits.

    Its circle (1 item) when the route stays out of it (always so for a circle zone); else the
    fewest-cornered of: its outline simplified outwards (within ``tol_m``, halved down to 1 cm,
    while the route stays out), the outline simplified within ``inner_m`` inside it (where the
    route hugs the outline nothing outward fits; the outline is grown beyond the obstacle by at
    least ``2 * inner_m``, so this still covers it), and the outline as it is.
    """
    circle = FenceCircle(z.center, z.radius_m, (z.name,))
    if z.outline is None or _clear(route, Point(z.center).buffer(z.radius_m, quad_segs=32)):
        return _Entry(risk, circle=circle)
    outline = Polygon(z.outline)
    found: list[Polygon] = [Polygon(outline.simplify(0.0).exterior)]
    t = tol_m
    while t >= 0.01:
        cand = _outward(outline, t)
        if cand is not None and _clear(route, cand):
            found.append(cand)
            break
        t /= 2.0
    if inner_m > 0.0:
        inside = outline.buffer(-inner_m, join_style="mitre").simplify(inner_m)
        if isinstance(inside, Polygon) and not inside.is_empty and inside.contains(outline.buffer(-2.0 * inner_m)):
            found.append(Polygon(inside.exterior))
    fits = [p for p in found if len(p.exterior.coords) - 1 <= max_vertices and _clear(route, p)]
    if not fits:
        return None
    best = min(fits, key=lambda p: len(p.exterior.coords))
    return _Entry(risk, polygon=FencePolygon(_ring(best), z.name))


def _risks(zones: tuple[Zone, ...], route_xy: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
    """Each zone's risk (``RISK``) and the route's distance from its centre, in bulk: through an
    STRtree of the route's segments, not a scan of the route per zone.

    The route's distance from a zone's shape is that of its nearest segment. A shape lies within
    its farthest vertex's distance ``reach`` of its centre, so a segment farther than ``u +
    reach`` from the centre (``u``: the shape's distance from the centre's nearest segment) is no
    nearer: the shape is measured against the one or two segments within that, not searched for
    among all by the tree (polygon distances in the tree's search were most of the fence's time
    at a thousand trees). The same GEOS distance either way, so the same figures (where the
    tree's search stops early at a tie, it can miss one an ulp nearer, which this finds); ``u``
    itself is one of them, so no zone is left without one whatever the rounding.
    """
    if not zones:
        return {}, {}
    shapes = zone_shapes(zones, quad_segs=16)  # (Point.buffer's default: the risks as they were)
    n = len(zones)
    near = np.zeros(n)
    centre = np.full(n, np.inf)
    if len(route_xy) > 1:
        segments = shapely.linestrings(np.stack([route_xy[:-1], route_xy[1:]], axis=1))
        tree = shapely.STRtree(segments)
        xy = np.array([z.center for z in zones], dtype=float)
        points = shapely.points(xy)
        (zone, seg), dist = tree.query_nearest(points, return_distance=True, all_matches=False)
        centre[zone] = dist
        first = np.zeros(n, dtype=int)
        first[zone] = seg
        corners, owner = shapely.get_coordinates(shapes, return_index=True)
        reach = np.zeros(n)
        np.maximum.at(reach, owner, np.hypot(*(corners - xy[owner]).T))
        near[:] = shapely.distance(shapes, segments[first])  # the nearest is no farther (u)
        zone, seg = tree.query(points, predicate="dwithin", distance=near + reach + _NEAR_MARGIN_M)
        np.minimum.at(near, zone, shapely.distance(shapes[zone], segments[seg]))
    risk = shapely.area(shapes) / (1.0 + near)
    names = [z.name for z in zones]
    return dict(zip(names, map(float, risk))), dict(zip(names, map(float, centre)))


def plan_fence(
    flight_area: Polygon,
    zones: tuple[Zone, ...],
    route_xy: np.ndarray,
    *,
    fence_capacity: int,
    max_circles: int,
    max_vertices: int,
    tolerance_m: float = FENCE_TOLERANCE_M,
    inner_m: float = 0.0,
) -> FencePlan:
    """The fence for a route: the inclusion polygon, and every zone once, as cheaply as it can be.

    The inclusion polygon contains the flight area and reaches at most ``tolerance_m`` beyond it
    (fewest corners; twice and four times that when the zones would not fit otherwise). Each zone
    is fenced once (holes are zones): by its circle when the route stays out of that circle (one
    item; a circle zone always), else by its outline simplified outwards as long as the route
    stays out of it (or within ``inner_m`` inside it where the route hugs it; ``_zone_entry``).
    When there are more circles than allowed (or than items left), the two whose covering circle
    is smallest are merged, as long as that circle stays clear of the route (a fence the route
    itself would breach is worse than none). Zones that still do not fit are named in
    ``left_out``, biggest risk (``RISK``) first, never dropped silently: the fence keeps the
    riskiest zones that fit.
    """
    route = LineString(route_xy) if len(route_xy) > 1 else None
    if route is not None:
        shapely.prepare(route)
    risk, centre_m = _risks(zones, route_xy)
    entries: list[_Entry] = []
    unfenceable: list[str] = []
    for z in zones:
        e = _zone_entry(z, route, risk[z.name], max_vertices, tolerance_m, inner_m)
        if e is None:
            unfenceable.append(z.name)
        else:
            entries.append(e)
    polygons = [e for e in entries if e.polygon is not None]
    circles = [e.circle for e in entries if e.circle is not None]
    need = sum(e.items for e in polygons)

    inclusions: dict[float, tuple[Polygon, float]] = {}
    stalled = False  # merging ran out of pairs it may merge: it would for a smaller budget too

    def inclusion_at(tol: float) -> tuple[Polygon, float]:
        if tol not in inclusions:
            inclusions[tol] = _inclusion(flight_area, max_vertices, tol)
        return inclusions[tol]

    def fit(tol: float, merged: list[FenceCircle]) -> tuple[FencePlan, list[FenceCircle]]:
        nonlocal stalled
        inclusion, beyond = inclusion_at(tol)
        ring = _ring(inclusion)
        budget = max(0, min(max_circles, fence_capacity - len(ring) - need))
        if len(merged) > budget and not stalled:
            merged = merge_circles(list(merged), route_xy, budget)
            stalled = len(merged) > budget
        plan = _fit(ring, beyond, polygons, merged, risk, centre_m, fence_capacity, max_circles, unfenceable, inner_m)
        return plan, merged

    fine = len(_ring(inclusion_at(tolerance_m)[0]))
    if len(circles) <= min(max_circles, fence_capacity - fine - need):
        return fit(tolerance_m, circles)[0]  # no circle to merge: the finest inclusion
    # merging needed: a coarser inclusion may make room. Coarsest first: merging is greedy, so
    # merging on from a larger budget's circles gives what merging from scratch would, and the
    # costly merge is done once
    coarse, merged = fit(4.0 * tolerance_m, circles)
    middle, merged = fit(2.0 * tolerance_m, merged)
    first, _ = fit(tolerance_m, merged)
    return min((first, middle, coarse), key=lambda p: len(p.left_out))  # ties: the finest inclusion


def _fit(
    inclusion: tuple[tuple[float, float], ...],
    beyond: float,
    polygons: list[_Entry],
    merged: list[FenceCircle],
    risk: dict[str, float],
    centre_m: dict[str, float],
    capacity: int,
    max_circles: int,
    unfenceable: list[str],
    inner_m: float,
) -> FencePlan:
    """The polygon entries and the (merged) circles that fit beside ``inclusion``, the riskiest first;
    once the circles run out, a circle zone may still go in as a polygon around or inside its circle
    (``_around``)."""
    room = capacity - len(inclusion)
    pool = polygons + [_Entry(sum(risk[n] for n in c.zones), circle=c) for c in merged]
    pool.sort(key=lambda e: (-e.risk, e.zones))
    kept: list[_Entry] = []
    left = list(unfenceable)
    n_circles = 0
    for e in pool:
        is_circle = e.circle is not None
        if e.items <= room and (not is_circle or n_circles < max_circles):
            kept.append(e)
            room -= e.items
            n_circles += is_circle
            continue
        one = e.circle is not None and len(e.circle.zones) == 1
        ring = _around(e.circle, centre_m[e.zones[0]], room, inner_m) if one and e.circle is not None else None
        if ring is not None:
            kept.append(_Entry(e.risk, polygon=FencePolygon(ring, e.circle.zones[0])))  # type: ignore[union-attr]
            room -= len(ring)
        else:
            left += list(e.zones)
    left.sort(key=lambda n: (-risk[n], n))
    return FencePlan(
        inclusion,
        tuple(e.polygon for e in kept if e.polygon is not None),
        tuple(e.circle for e in kept if e.circle is not None),
        tuple(left),
        beyond,
    )


def _around(c: FenceCircle, centre_m: float, room: int, inner_m: float) -> tuple[tuple[float, float], ...] | None:
    """A regular polygon of at most ``room`` corners for circle ``c``, whose centre the route passes
    ``centre_m`` from: the fewest-cornered one around it (3 to 6 corners, wholly within
    ``centre_m`` of the centre, so the route keeps out), else the fewest-cornered one inside it whose
    sides stay within ``2 * inner_m`` of the circle (it still covers what the zone keeps out, and the
    route, outside the circle, never enters it); None when neither fits."""

    def ring(k: int, r: float) -> tuple[tuple[float, float], ...]:
        a = np.pi / 2 + 2 * np.pi * np.arange(k) / k
        return tuple((float(c.center[0] + r * np.cos(t)), float(c.center[1] + r * np.sin(t))) for t in a)

    for k in range(3, min(6, room) + 1):
        corner = c.radius_m / math.cos(math.pi / k)  # its sides touch the circle
        if corner <= centre_m:
            return ring(k, corner)
    for k in range(3, room + 1):
        if c.radius_m * (1.0 - math.cos(math.pi / k)) <= 2.0 * inner_m:
            return ring(k, c.radius_m)  # its corners on the circle
    return None


def fence_items(fence: FencePlan, frame: LocalFrame) -> list[MissionItem]:
    """Fence items: polygon vertices (inclusion, then holes), then exclusion circles; frame GLOBAL."""
    out: list[MissionItem] = []
    for poly, command in [(fence.inclusion, Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION)] + [
        (h.vertices, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION) for h in fence.exclusions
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
