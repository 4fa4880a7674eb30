"""The whole route: home, transit, passes with their detours, turns, return; with its speed plan."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
from shapely.geometry import LineString, Point, Polygon
from shapely.prepared import prep

from ..errors import PlanningError
from .cells import ordered_passes
from .clearance import ClearanceChecker
from .dubins import dubins_shortest
from .headland import Piece, cut, headland_rounds, loop_from, reversed_path
from .modes import Turning
from .passes import Pass, pass_axes
from .planner import ClusterCache, Plan, Problem, pass_lines, plan
from .search import Search
from .segments import Segment, points_along, sample_path, samples_of, split_segment
from .turns import STRATEGIES, turn_segments, turn_speed_radius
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

    def on(self, segment: Segment) -> RouteSegment:
        """This piece's settings over ``segment`` (a part of it); ``dataclasses.replace`` is slow
        for the tens of thousands of cuts a farm-sized field's spray control makes."""
        return RouteSegment(segment, self.speed_m_s, self.spraying, self.kind, self.pump_on, self.pass_index)

    def sprayed(self, spraying: bool, pump_on: bool | None) -> RouteSegment:
        """This piece with its spray and pump state set."""
        return RouteSegment(self.segment, self.speed_m_s, spraying, self.kind, pump_on, self.pass_index)


@dataclass(frozen=True, slots=True)
class Route:
    """A flyable route: one continuous curvature-bounded path from home back to home."""

    strategy: str
    plan: Plan
    segments: tuple[RouteSegment, ...]
    pass_order: tuple[int, ...]
    home: tuple[float, float]
    limits: VehicleLimits
    notes: tuple[str, ...] = ()  # what the route leaves out that was asked for (headland rounds)
    circled: tuple[str, ...] = ()  # polygon zones detoured by their enclosing circle: no route with them cut out
    # ``sampled`` per chord tolerance: the fence, the report and the GeoJSON export ask for the same
    _samples: dict[float, tuple[np.ndarray, np.ndarray]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __getstate__(self) -> list[Any]:
        """The fields without the ``sampled`` cache: a copy or pickle samples afresh."""
        return [getattr(self, f.name) for f in fields(self) if f.name != "_samples"]

    def __setstate__(self, state: list[Any]) -> None:
        for f, value in zip((f for f in fields(self) if f.name != "_samples"), state):
            object.__setattr__(self, f.name, value)
        object.__setattr__(self, "_samples", {})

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
        """(N, 2) points along the route within ``chord_tol_m`` of it, and the speed at each
        (found once per tolerance; read only)."""
        if chord_tol_m not in self._samples:
            self._samples[chord_tol_m] = self._sample(chord_tol_m)
        return self._samples[chord_tol_m]

    def _sample(self, chord_tol_m: float) -> tuple[np.ndarray, np.ndarray]:
        xy, count = samples_of([r.segment for r in self.segments], chord_tol_m)
        speeds = [r.speed_m_s for r in self.segments]
        speed = np.append(np.repeat(speeds, count), speeds[-1])
        xy.flags.writeable = speed.flags.writeable = False  # shared by every caller
        return xy, speed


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
    shared = _Shared(problem, limits.turn_radius_m)  # the swaths, the router and its answers, once
    headland, notes = _headland(problem, limits.turn_radius_m, shared.router)
    for name in names:
        try:
            route = _route(problem, limits, name, method, search, home, cache, headland, shared)
            fitted.append(replace(route, notes=notes + route.notes))
        except _DoesNotFit as exc:
            reasons.append(str(exc) if len(names) == 1 else f"{name}: {exc}")
        except PlanningError:
            if not problem.cut_zones:
                raise
            reasons.append(f"{name}: no safe plan with the polygon zones cut out")
    if not fitted and problem.cut_zones:
        # Safe before short: the polygon zones detoured by their enclosing circles (which hold
        # their outlines), as a field without cut zones is planned; the area lines show the cost.
        route = plan_route(
            replace(problem, cut_polygons=False), limits, turning=turning, method=method, search=search, home=home
        )
        return replace(route, circled=tuple(problem.zones[i].name for i in sorted(problem.cut_zones)))
    if not fitted:
        what = f"the {names[0]} turning strategy does not fit" if len(names) == 1 else "no turning strategy fits"
        raise PlanningError(f"{what}: " + "; ".join(reasons), key="[planner] turning")
    return min(fitted, key=lambda r: r.flight_time_s)


def _headland(problem: Problem, rz: float, router: _Router) -> tuple[tuple[Round, ...], tuple[str, ...]]:
    """The problem's headland rounds as closed loops that stay in the flight area, going round the
    zones on them (spray off), and notes on the rounds left out (holes get no rounds of their own)."""
    if problem.headland_passes == 0:
        return (), ()
    rounds, notes = headland_rounds(problem.field, problem.headland_passes, problem.pass_spacing_m, rz, router.clear)
    kept = []
    for r in rounds:
        if router.checker.leaves_area(r.segments):
            notes.append(f"headland round {r.number} leaves the flight area at a corner: not flown")
            continue
        try:
            kept.append((r.number, tuple(_around_zones(router, [(s, True) for s in r.segments]))))
        except _DoesNotFit as exc:
            notes.append(f"headland round {r.number}: {exc}: not flown")
    return tuple(kept), tuple(notes)


Round = tuple[int, tuple[Piece, ...]]  # a headland round's number (1 = outermost) and its closed loop
_MAX_ROUND_DETOURS = 64
_ROUND_CLEAR_RZ = (1.5, 3.0, 5.0)  # a round leaves off this many turn radii beyond a zone to go round it


def _around_zones(router: _Router, loop: list[Piece]) -> list[Piece]:
    """``loop`` with each stretch near a zone in its way replaced by the router's clear connection
    round it (spray off): the round resumes on its own line beyond the zone. The stretch left off
    is the shortest of ``_ROUND_CLEAR_RZ`` that the router finds a way round."""
    for _ in range(_MAX_ROUND_DETOURS):
        hit = router.checker.zone_violation([sg for sg, _ in loop])
        if hit is None or hit.zone_index is None:
            return loop
        z = router.checker.zones[hit.zone_index]
        total = sum(sg.length_m for sg, _ in loop)
        d = np.arange(0.0, total, 0.25)
        dist = np.hypot(*(points_along([sg for sg, _ in loop], d) - np.asarray(z.center)).T)
        far = int(np.argmax(dist))
        loop = loop_from(loop, float(d[far]))  # start far from the zone: the stretch near it is inside
        d = (d - d[far]) % total
        for k, lead in enumerate(_ROUND_CLEAR_RZ):
            near = d[dist < z.radius_m + lead * router.rz]
            before, after = cut(loop, 0.0, float(near.min())), cut(loop, float(near.max()), total)
            if not before or not after:
                raise _DoesNotFit(f"zone {z.name!r} is in the way of all of it")
            a, b = before[-1][0], after[0][0]
            try:
                way = router.connect((*a.end, a.end_heading_rad), (*b.start, b.start_heading_rad), "round")
            except _DoesNotFit:
                if k + 1 == len(_ROUND_CLEAR_RZ):
                    raise _DoesNotFit(f"no clear way round zone {z.name!r}") from None
                continue
            loop = before + [(sg, False) for sg in way] + after
            break
    raise _DoesNotFit("too many zones in the way")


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
    headland: tuple[Round, ...] = (),
    shared: _Shared | None = None,
) -> Route:
    shared = shared or _Shared(problem, limits.turn_radius_m)
    swaths = shared.swaths
    if not swaths:
        raise PlanningError("the field yields no pass: is it narrower than the swath?")
    router = shared.router
    passes, slow_after = ordered_passes(
        swaths,
        strategy,
        problem.spray_radius_m,
        limits.turn_radius_m,
        problem.zones if problem.cut_polygons else (),
        router.clear,
        spacing_m=problem.pass_spacing_m,
    )
    p = shared.plan(passes, lambda: plan(problem, method, search, passes, cache))
    _, normal = pass_axes(problem.pass_angle_rad)
    v = limits.speed_m_s
    out: list[RouteSegment] = []
    first = p.passes[0]
    start_xy = first.segments[0].start
    home_xy = start_xy if home is None else home
    loops = list(headland)
    round_index = 1 + max(pp.pass_.index for pp in p.passes)  # headland rounds number on after the passes
    first_pose = _pose(first.pass_, start_xy)
    skipped: list[str] = []
    if loops and problem.headland_first:
        pieces, pose, skipped = _headland_pieces(
            router, loops, _pose_towards(home_xy, start_xy), round_index, v, home_xy
        )
        out += pieces
    if out:
        out += [RouteSegment(s, v, False, "turn") for s in router.connect(pose, first_pose, "way to the first pass")]
    elif math.dist(home_xy, start_xy) > 1e-9:
        out += [RouteSegment(s, v, False, "transit") for s in _from_home(router, home_xy, first_pose)]
    for i, pp in enumerate(p.passes):
        out += [RouteSegment(s, v, True, "pass", pass_index=pp.pass_.index) for s in pp.segments]
        if i + 1 == len(p.passes):
            break
        nxt = p.passes[i + 1]
        a, b = pp.pass_, nxt.pass_
        gap = abs(_lateral(b.start, normal) - _lateral(a.start, normal))
        may_slow = i in slow_after
        speed, radius = turn_speed_radius(limits, gap, may_slow)
        a_pose, b_pose = _pose(a, pp.segments[-1].end), _pose(b, nxt.segments[0].start)
        path, direct = shared.turn(a_pose, b_pose, radius, f"turn after pass {a.index}")
        out += [RouteSegment(s, speed if direct else v, False, "turn") for s in path]
    last = p.passes[-1]
    end_pose = _pose(last.pass_, last.segments[-1].end)
    if loops and not problem.headland_first:
        pieces, end_pose, skipped = _headland_pieces(router, loops[::-1], end_pose, round_index, v)
        out += pieces
    back = shared.home_from(end_pose, home_xy)
    out += [RouteSegment(s, v, False, "return") for s in back]
    out = _brake_before_slow_pieces(out, limits)
    pass_order = tuple(pp.pass_.index for pp in p.passes)
    route = Route(strategy, p, tuple(out), pass_order, home_xy, limits, tuple(skipped))
    _check_fits(route, problem)
    return route


def _pose_towards(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float, float]:
    """Point ``a`` heading for ``b``."""
    return (a[0], a[1], math.atan2(b[1] - a[1], b[0] - a[0]))


def _from_home(router: _Router, home_xy: tuple[float, float], pose: tuple[float, float, float]) -> list[Segment]:
    """Take-off transit: from home, heading for ``pose``'s point, to ``pose``."""
    path = turn_segments(_pose_towards(home_xy, pose[:2]), pose, router.rz)
    return path if router.clear(path) else router.connect(_pose_towards(home_xy, pose[:2]), pose, "transit")


def _headland_pieces(
    router: _Router,
    loops: list[Round],
    pose: tuple[float, float, float],
    first_index: int,
    speed_m_s: float,
    home_xy: tuple[float, float] | None = None,
) -> tuple[list[RouteSegment], tuple[float, float, float], list[str]]:
    """The headland rounds flown one after the other from ``pose`` (from home, at ``home_xy``,
    when given), each entered where the connection to it is shortest; and the pose they end in.

    Each round is sprayed as its own pass (index ``first_index`` + its position); the connections,
    and the ways round zones on a round, are turns (pump off) planned by the router, so they clear
    every zone. A round with no clear way onto it is left out (and said so in the notes returned).
    """
    out: list[RouteSegment] = []
    notes: list[str] = []
    for k, (number, loop) in enumerate(loops):
        flown = _entry(loop, pose, router.rz)
        first, last = flown[0][0], flown[-1][0]
        start = (*first.start, first.start_heading_rad)
        try:
            if not out and home_xy is not None:
                way = _from_home(router, home_xy, start) if math.dist(home_xy, start[:2]) > 1e-9 else []
            else:
                way = router.connect(pose, start, "headland")
        except _DoesNotFit:
            notes.append(f"headland round {number}: no clear way onto it from the route: not flown")
            continue
        kind = "transit" if not out and home_xy is not None else "turn"
        out += [RouteSegment(s, speed_m_s, False, kind) for s in way]
        out += [
            RouteSegment(s, speed_m_s, True, "pass", pass_index=first_index + k)
            if sprayed
            else RouteSegment(s, speed_m_s, False, "turn")
            for s, sprayed in flown
        ]
        pose = (*last.end, last.end_heading_rad)
    return out, pose, notes


def _entry(loop: tuple[Piece, ...], pose: tuple[float, float, float], rz: float) -> list[Piece]:
    """``loop`` (either way round) from the point where the Dubins path from ``pose`` to it is
    shortest, among the point nearest to ``pose`` and points up to 8 turn radii on from it."""
    best: list[Piece] = []
    best_len = math.inf
    for way in (list(loop), reversed_path(loop)):
        near = LineString(sample_path([sg for sg, _ in way], 0.05)).project(Point(pose[:2]))
        for j in range(9):
            flown = loop_from(way, near + j * rz)
            s0 = flown[0][0]
            length = dubins_shortest(pose, (*s0.start, s0.start_heading_rad), rz).length_m
            if length < best_len - 1e-9:
                best, best_len = flown, length
    return best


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
        self.polygons = any(z.outline is not None for z in problem.zones)  # legs must turn away from outlines
        self.area = prep(problem.flight_area.buffer(1e-6))
        hull = problem.field.convex_hull.buffer(problem.margin_m / 2.0, join_style="mitre")
        inner = problem.field.buffer(-rz, join_style="mitre")
        points = [tuple(c) for c in np.asarray(hull.exterior.coords)[:-1]]
        for part in getattr(inner, "geoms", [inner]):
            if not part.is_empty:
                points += [tuple(c) for c in np.asarray(part.exterior.coords)[:-1]]
        self.vias = [(float(x), float(y)) for x, y in dict.fromkeys(points)]
        self._legs: dict[str, list[Segment]] = {}

    def clear(self, segs: list[Segment]) -> bool:
        return self.checker.zone_violation(segs) is None and not self.checker.leaves_area(segs)

    def _leg(
        self, a: tuple[float, float, float], b: tuple[float, float], headings: int = 36, clear: bool = False
    ) -> list[Segment]:
        """The shortest Dubins path from pose ``a`` to point ``b``; with ``clear``, the shortest
        clear one among the shorter half, or none (a pose facing a polygon zone must turn away first)."""
        key = repr((a, b, headings, clear))  # repr: -0.0 is not 0.0 (an arc's centre keeps its sign)
        if key not in self._legs:  # a via search asks for the same first leg option after option
            arrive = [2 * math.pi * k / headings for k in range(headings)]
            paths = (dubins_shortest(a, (*b, h), self.rz) for h in arrive)
            if clear:
                ranked = sorted(paths, key=lambda d: d.length_m)
                fits = (segs for segs in (d.segments() for d in ranked[:8]) if self.clear(segs))
                self._legs[key] = next(fits, [])
            else:
                self._legs[key] = min(paths, key=lambda d: d.length_m).segments()
        return list(self._legs[key])

    def _via(
        self, start: tuple[float, float, float], end: tuple[float, float, float] | tuple[float, float], what: str
    ) -> list[Segment]:
        goal = (end[0], end[1])
        vias = self.vias + self._round_zones(start, end) + self._round_outlines_near(start, goal)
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
                piece = self._leg(pose, w, clear=self.polygons)
                if not piece and math.dist(pose[:2], w) > 1e-9:
                    break  # no clear way to this point: the option fails here
                segs += piece
                pose = (w[0], w[1], piece[-1].end_heading_rad) if piece else pose
            else:
                last = (
                    dubins_shortest(pose, end, self.rz).segments()
                    if len(end) == 3
                    else self._leg(pose, goal, clear=self.polygons)
                )
                if (last or math.dist(pose[:2], goal) <= 1e-9) and self.clear(segs + last):
                    return segs + last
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
        if z.outline is not None:  # the corners of its outline, grown by more than a turn
            grown = Polygon(z.outline).buffer(1.2 * self.rz, join_style="mitre", mitre_limit=3.0)
            return [(float(x), float(y)) for x, y in list(grown.exterior.coords)[:-1]]
        r = z.radius_m + 1.2 * self.rz
        return [
            (z.center[0] + r * math.cos(a), z.center[1] + r * math.sin(a))
            for a in (2.0 * math.pi * k / 8 for k in range(8))
        ]

    def _round_outlines_near(self, a: tuple[float, ...], b: tuple[float, float]) -> list[tuple[float, float]]:
        """Points round the polygon zones close to either end: a pass end a turn before an outline
        is left, or entered, round that outline."""
        out: list[tuple[float, float]] = []
        for z in self.checker.zones:
            if z.outline is None:
                continue
            poly = Polygon(z.outline)
            if min(poly.distance(Point(a[:2])), poly.distance(Point(b))) < 3.0 * self.rz:
                grown = poly.buffer(1.2 * self.rz, join_style="mitre", mitre_limit=3.0)
                out += [(float(x), float(y)) for x, y in list(grown.exterior.coords)[:-1]]
        return out

    def connect(self, a: tuple[float, float, float], b: tuple[float, float, float], what: str) -> list[Segment]:
        """From pose ``a`` to pose ``b``, clear, at r_z."""
        direct = dubins_shortest(a, b, self.rz).segments()
        return direct if self.clear(direct) else self._via(a, b, what)

    def home(self, from_xy: tuple[float, float], last: Pass, home: tuple[float, float]) -> list[Segment]:
        """Back home from the end of the last pass (any arrival heading)."""
        return self.home_from(_pose(last, from_xy), home)

    def home_from(self, start: tuple[float, float, float], home: tuple[float, float]) -> list[Segment]:
        """Back home from pose ``start`` (any arrival heading)."""
        if math.dist(start[:2], home) < 1e-9:
            return []
        direct = self._leg(start, home)
        if self.clear(direct):
            return direct
        try:
            return self._via(start, home, "way back home")
        except _DoesNotFit:
            raise _DoesNotFit("no clear way back home (set [mission] home elsewhere)") from None


_Pose = tuple[float, float, float]


class _Shared:
    """What every turning strategy's route of one problem shares: the swath lines, the router, and
    the router's answers (a turn between two poses, the way home from a pose), each found once."""

    def __init__(self, problem: Problem, rz: float) -> None:
        self.swaths = pass_lines(problem)
        self.router = _Router(problem, rz)
        self._turns: dict[tuple[_Pose, _Pose, float], tuple[list[Segment], bool]] = {}
        self._home: dict[tuple[_Pose, tuple[float, float]], list[Segment] | _DoesNotFit] = {}
        self._plans: dict[str, Plan] = {}

    def plan(self, passes: list[Pass], make: Callable[[], Plan]) -> Plan:
        """The plan of ``passes`` in this order (``make`` plans it): strategies that fly the passes
        in the same order and directions (slow-down and bulb, often) share one plan. Keyed by the
        passes' repr, which tells -0.0 from 0.0."""
        key = repr(passes)
        if key not in self._plans:
            self._plans[key] = make()
        return self._plans[key]

    def turn(self, a: _Pose, b: _Pose, radius_m: float, what: str) -> tuple[list[Segment], bool]:
        """The turn from pose ``a`` to ``b`` at ``radius_m``, and whether it is the direct Dubins
        path (else the router's connection at r_z, flown at full speed)."""
        key = (a, b, radius_m)
        if key not in self._turns:
            path = turn_segments(a, b, radius_m)
            direct = self.router.clear(path)
            if not direct:  # e.g. across the notch of an L or U: round it inside the flight area
                path = self.router.connect(a, b, what)
            self._turns[key] = (path, direct)
        return self._turns[key]

    def home_from(self, start: _Pose, home: tuple[float, float]) -> list[Segment]:
        key = (start, home)
        if key not in self._home:
            try:
                self._home[key] = self.router.home_from(start, home)
            except _DoesNotFit as exc:
                self._home[key] = exc
        found = self._home[key]
        if isinstance(found, _DoesNotFit):
            raise found
        return found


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
    planned = {pp.pass_.index for pp in route.plan.passes}
    # the detours were checked when they were planned (headland rounds are checked here)
    others = [r for r in route.segments if not (r.kind == "pass" and r.pass_index in planned)]
    for r in itertools.compress(others, checker.may_meet_zones([r.segment for r in others]).tolist()):
        hit = checker.zone_violation([r.segment])
        if hit is not None and hit.zone_index is not None:
            raise _DoesNotFit(f"a {r.kind} enters zone {problem.zones[hit.zone_index].name!r}")
