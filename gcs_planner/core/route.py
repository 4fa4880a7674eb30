"""The whole route: home, transit, passes with their detours, turns, return; with its speed plan."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from shapely.geometry import LineString, Point
from shapely.prepared import prep

from ..errors import PlanningError
from .clearance import ClearanceChecker
from .dubins import dubins_shortest
from .modes import Turning
from .passes import Pass, fly_lines, generate_passes, lines_of, pass_axes
from .planner import ClusterCache, Plan, Problem, plan
from .search import Search
from .segments import Segment, split_segment
from .turns import STRATEGIES, line_order, turn_segments, turn_speed_radius
from .vehicle import VehicleLimits

__all__ = ["RouteSegment", "Route", "plan_route", "way_home", "NoWayHome", "TURNING", "STRATEGIES"]

TURNING = tuple(Turning)


@dataclass(frozen=True, slots=True)
class RouteSegment:
    """One analytic piece of the route with its commanded speed and whether the pump is on."""

    segment: Segment
    speed_m_s: float
    spraying: bool  # spray reaches the ground along this piece
    kind: str  # transit | pass | turn | return
    pump_on: bool | None = None  # the pump's command state here (earlier than spraying by the pump's latency)
    pass_index: int | None = None  # the pass this piece belongs to

    @property
    def pump(self) -> bool:
        return self.spraying if self.pump_on is None else self.pump_on


@dataclass(frozen=True, slots=True)
class Route:
    """A flyable route: one continuous curvature-bounded path from home back to home."""

    strategy: str
    plan: Plan
    segments: tuple[RouteSegment, ...]
    pass_order: tuple[int, ...]
    home: tuple[float, float]
    limits: VehicleLimits

    @property
    def total_length_m(self) -> float:
        return sum(r.segment.length_m for r in self.segments)

    @property
    def turn_length_m(self) -> float:
        return sum(r.segment.length_m for r in self.segments if r.kind == "turn")

    @property
    def speed_changes(self) -> int:
        """Commanded speed changes along the route (take-off and landing not counted)."""
        speeds = [r.speed_m_s for r in self.segments if r.segment.length_m > 0]
        return sum(1 for a, b in zip(speeds, speeds[1:]) if not math.isclose(a, b, rel_tol=1e-9))

    @property
    def flight_time_s(self) -> float:
        """Time along the route: each piece at its speed, plus the time lost accelerating from
        rest, at each speed change, and braking to rest at the end (``max_accel``)."""
        segs = [r for r in self.segments if r.segment.length_m > 0]
        if not segs:
            return 0.0
        t = sum(r.segment.length_m / r.speed_m_s for r in segs)
        t += sum(self.limits.speed_change_loss_s(a.speed_m_s, b.speed_m_s) for a, b in zip(segs, segs[1:]))
        # from rest to the first speed and from the last speed to rest: v / (2 a) each
        return t + (segs[0].speed_m_s + segs[-1].speed_m_s) / (2 * self.limits.max_accel_m_s2)

    def sampled(self, chord_tol_m: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) points along the route within ``chord_tol_m`` of it, and the speed at each."""
        pts, speeds = [], []
        for r in self.segments:
            s = r.segment.sample(chord_tol_m)
            pts.append(s)
            speeds.append(np.full(len(s), r.speed_m_s))
        last = self.segments[-1]
        pts.append(np.array([last.segment.end]))
        speeds.append(np.array([last.speed_m_s]))
        return np.concatenate(pts), np.concatenate(speeds)


def plan_route(
    problem: Problem,
    limits: VehicleLimits,
    *,
    turning: str = "auto",
    method: str = "improved",
    search: Search | None = None,
    home: tuple[float, float] | None = None,
) -> Route:
    """Plan the whole route with one turning strategy, or with ``auto`` the fastest that fits.

    A strategy fits when every piece of its route stays in the flight area and clears every zone.
    """
    if turning not in TURNING:
        raise ValueError(f"turning must be one of {TURNING}, got {turning!r}")
    if home is not None and not problem.flight_area.buffer(1e-9).contains(Point(home)):
        raise PlanningError(
            f"home {home} is outside the flight area (the field grown by its margin)", key="[mission] home"
        )
    names = STRATEGIES if turning == "auto" else (turning,)
    fitted, reasons = [], []
    cache: ClusterCache = {}  # the detours of each directed pass, planned once for every strategy
    for name in names:
        try:
            fitted.append(_route(problem, limits, name, method, search, home, cache))
        except _DoesNotFit as exc:
            reasons.append(str(exc) if len(names) == 1 else f"{name}: {exc}")
    if not fitted:
        what = f"the {names[0]} turning strategy does not fit" if len(names) == 1 else "no turning strategy fits"
        raise PlanningError(f"{what}: " + "; ".join(reasons), key="[planner] turning")
    return min(fitted, key=lambda r: r.flight_time_s)


class _DoesNotFit(Exception):
    pass


NoWayHome = _DoesNotFit  # no clear way between two poses (the name sorties and other stages use)


def _pose(p: Pass, point: tuple[float, float]) -> tuple[float, float, float]:
    """``point`` with the heading of pass ``p``."""
    ux, uy = p.direction
    return (point[0], point[1], math.atan2(uy, ux))


def _route(
    problem: Problem,
    limits: VehicleLimits,
    strategy: str,
    method: str,
    search: Search | None,
    home: tuple[float, float] | None,
    cache: ClusterCache | None = None,
) -> Route:
    swath = 2.0 * problem.spray_radius_m
    lines = lines_of(generate_passes(problem.field, problem.pass_angle_rad, swath))
    if not lines:
        raise PlanningError("the field yields no pass: is it narrower than the swath?")
    order = line_order(strategy, len(lines), problem.spray_radius_m, limits.turn_radius_m)
    passes = fly_lines(lines, list(order.order))
    p = plan(problem, method, search, passes, cache)
    _, normal = pass_axes(problem.pass_angle_rad)
    v, rz = limits.speed_m_s, limits.turn_radius_m
    line_pos = {line[0].line_index: k for k, line in enumerate(lines)}
    out: list[RouteSegment] = []
    router = _Router(problem, rz)
    first = p.passes[0]
    start_xy = first.segments[0].start
    home_xy = start_xy if home is None else home
    if math.dist(home_xy, start_xy) > 1e-9:
        heading = math.atan2(start_xy[1] - home_xy[1], start_xy[0] - home_xy[0])
        path = turn_segments((*home_xy, heading), _pose(first.pass_, start_xy), rz)
        if not router.clear(path):
            path = router.connect((*home_xy, heading), _pose(first.pass_, start_xy), "transit")
        out += [RouteSegment(s, v, False, "transit") for s in path]
    for i, pp in enumerate(p.passes):
        out += [RouteSegment(s, v, True, "pass", pass_index=pp.pass_.index) for s in pp.segments]
        if i + 1 == len(p.passes):
            break
        nxt = p.passes[i + 1]
        a, b = pp.pass_, nxt.pass_
        gap = abs(_lateral(b.start, normal) - _lateral(a.start, normal))
        k = order.order.index(line_pos[a.line_index])
        may_slow = k in order.slow_turns and a.line_index != b.line_index
        speed, radius = turn_speed_radius(limits, gap, may_slow)
        a_pose, b_pose = _pose(a, pp.segments[-1].end), _pose(b, nxt.segments[0].start)
        path = turn_segments(a_pose, b_pose, radius)
        if not router.clear(path):  # e.g. across the notch of an L or U: round it inside the flight area
            path, speed = router.connect(a_pose, b_pose, f"turn after pass {a.index}"), v
        out += [RouteSegment(s, speed, False, "turn") for s in path]
    last = p.passes[-1]
    back = router.home(last.segments[-1].end, last.pass_, home_xy)
    out += [RouteSegment(s, v, False, "return") for s in back]
    out = _brake_before_slow_pieces(out, limits)
    route = Route(strategy, p, tuple(out), tuple(pp.pass_.index for pp in p.passes), home_xy, limits)
    _check_fits(route, problem)
    return route


def _brake_before_slow_pieces(out: list[RouteSegment], limits: VehicleLimits) -> list[RouteSegment]:
    """Command each slow-down early enough to be at the slower speed where the slow piece starts.

    An autopilot changes speed when it reaches the waypoint carrying DO_CHANGE_SPEED and then
    brakes at its acceleration limit, so a slow turn commanded at its own start would be entered
    at cruise speed. The pieces within (v1^2 - v2^2) / 2a before it get the slower speed (the
    piece where braking must begin is split there); nothing moves, only the speeds.
    """
    res = list(out)
    i = 1
    while i < len(res):
        v_prev, v_new = res[i - 1].speed_m_s, res[i].speed_m_s
        if v_new < v_prev - 1e-9:
            need = (v_prev**2 - v_new**2) / (2.0 * limits.max_accel_m_s2)
            j = i - 1
            while j >= 0 and need > 1e-9 and res[j].speed_m_s > v_new + 1e-9:
                r = res[j]
                length = r.segment.length_m
                if length > need + 1e-6:
                    head, tail = split_segment(r.segment, length - need)
                    res[j : j + 1] = [replace(r, segment=head), replace(r, segment=tail, speed_m_s=v_new)]
                    i += 1
                    break
                res[j] = replace(r, speed_m_s=v_new)
                need -= length
                j -= 1
        i += 1
    return res


def _lateral(xy: tuple[float, float], normal: tuple[float, float]) -> float:
    return xy[0] * normal[0] + xy[1] * normal[1]


class _Router:
    """Connections between poses that clear every zone and stay in the flight area.

    The shortest Dubins path when it is clear; otherwise through one or two via points (corners
    of the field's hull and of the field shrunk by r_z, so a path can round the inside corner of
    an L or U notch), shortest first, the straight polyline through them tried before any curve.
    """

    _TRIES = 80

    def __init__(self, problem: Problem, rz: float) -> None:
        self.rz = rz
        self.checker = ClearanceChecker(problem.zones, problem.flight_area)
        self.area = prep(problem.flight_area.buffer(1e-6))
        hull = problem.field.convex_hull.buffer(problem.margin_m / 2.0, join_style="mitre")
        inner = problem.field.buffer(-rz, join_style="mitre")
        points = [tuple(c) for c in np.asarray(hull.exterior.coords)[:-1]]
        for part in getattr(inner, "geoms", [inner]):
            if not part.is_empty:
                points += [tuple(c) for c in np.asarray(part.exterior.coords)[:-1]]
        self.vias = [(float(x), float(y)) for x, y in dict.fromkeys(points)]

    def clear(self, segs: list[Segment]) -> bool:
        return self.checker.zone_violation(segs) is None and not self.checker.leaves_area(segs)

    def _leg(self, a: tuple[float, float, float], b: tuple[float, float], headings: int = 36) -> list[Segment]:
        arrive = [2 * math.pi * k / headings for k in range(headings)]
        return min((dubins_shortest(a, (*b, h), self.rz) for h in arrive), key=lambda d: d.length_m).segments()

    def _via(
        self, start: tuple[float, float, float], end: tuple[float, float, float] | tuple[float, float], what: str
    ) -> list[Segment]:
        goal = (end[0], end[1])
        vias = self.vias + self._round_zones(start, end)
        options: list[list[tuple[float, float]]] = [[c] for c in vias]
        options += [[c, d] for c in vias for d in vias if c != d]
        options.sort(key=lambda w: sum(math.dist(a, b) for a, b in zip([start[:2], *w], [*w, goal])))
        tried = 0
        for waypoints in options:
            if tried >= self._TRIES:
                break
            if not self.area.contains(LineString([start[:2], *waypoints, goal])):
                continue  # the straight way through these points already leaves the area
            tried += 1
            segs: list[Segment] = []
            pose = start
            for w in waypoints:
                piece = self._leg(pose, w)
                segs += piece
                pose = (w[0], w[1], piece[-1].end_heading_rad) if piece else pose
            segs += dubins_shortest(pose, end, self.rz).segments() if len(end) == 3 else self._leg(pose, goal)
            if self.clear(segs):
                return segs
        raise _DoesNotFit(f"no clear way for the {what} (inside the flight area, clear of every zone)")

    def _round_zones(
        self, start: tuple[float, float, float], end: tuple[float, float, float] | tuple[float, float]
    ) -> list[tuple[float, float]]:
        """Points round the zones in the way of the direct connection (a tree at a pass end)."""
        direct = (
            dubins_shortest(start, end, self.rz).segments() if len(end) == 3 else self._leg(start, (end[0], end[1]))
        )
        hit = self.checker.zone_violation(direct)
        if hit is None or hit.zone_index is None:
            return []
        z = self.checker.zones[hit.zone_index]
        r = z.radius_m + 1.2 * self.rz
        return [
            (z.center[0] + r * math.cos(a), z.center[1] + r * math.sin(a))
            for a in (2.0 * math.pi * k / 8 for k in range(8))
        ]

    def connect(self, a: tuple[float, float, float], b: tuple[float, float, float], what: str) -> list[Segment]:
        """From pose ``a`` to pose ``b``, clear, at r_z."""
        direct = dubins_shortest(a, b, self.rz).segments()
        return direct if self.clear(direct) else self._via(a, b, what)

    def home(self, from_xy: tuple[float, float], last: Pass, home: tuple[float, float]) -> list[Segment]:
        """Back home from the end of the last pass (any arrival heading)."""
        if math.dist(from_xy, home) < 1e-9:
            return []
        start = _pose(last, from_xy)
        direct = self._leg(start, home)
        if self.clear(direct):
            return direct
        try:
            return self._via(start, home, "way back home")
        except _DoesNotFit:
            raise _DoesNotFit("no clear way back home (set [mission] home elsewhere)") from None


def way_home(
    from_xy: tuple[float, float], last: Pass, home: tuple[float, float], problem: Problem, rz: float
) -> list[Segment]:
    """A clear way from ``from_xy`` (heading along ``last``) to ``home``; raises NoWayHome."""
    if _last_router[0] is not problem or _last_router[1] != rz:  # callers ask many times for one field
        _last_router[:] = [problem, rz, _Router(problem, rz)]
    router: _Router = _last_router[2]
    return router.home(from_xy, last, home)


_last_router: list[Any] = [None, None, None]


def _check_fits(route: Route, problem: Problem) -> None:
    # the checker samples arcs finely inside a slightly shrunk area: no arc bulges out between samples
    checker = ClearanceChecker(problem.zones, problem.flight_area)
    outside = [route.segments[i].kind for i in checker.pieces_leaving_area([r.segment for r in route.segments])]
    if outside:
        raise _DoesNotFit(f"the {outside[0]} leaves the flight area (field + margin)")
    for r in route.segments:
        if r.kind == "pass":
            continue  # the detours were checked when they were planned
        hit = checker.zone_violation([r.segment])
        if hit is not None and hit.zone_index is not None:
            raise _DoesNotFit(f"a {r.kind} enters zone {problem.zones[hit.zone_index].name!r}")
