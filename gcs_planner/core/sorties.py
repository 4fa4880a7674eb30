"""A spray job split into sorties by tank, endurance and mission-item limits (pure: no I/O).

The planned, spray-switched route is cut into consecutive pieces of work; each becomes a complete
route of its own: from the refill point out to where its work starts, the work, and back. A
sortie ends at a pass end where that costs no extra sortie, inside a pass where it must. A sortie
that starts inside a pass re-enters it on its own line (the route's own straight piece before the
breakpoint, flown with the spray off) so that it is at speed with the pump on at the breakpoint:
the spray of one sortie stops, and the next one's starts, exactly there (no gap, no double dose).

Transits are ``route``'s own clear way home (a Dubins path clear of every zone, inside the flight
area, through headland corners when it must), flown backwards on the way out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import Point

from ..errors import PlanningError
from .pace import PaceLimits, flown_time_s, pump_commands
from .passes import Pass
from .planner import Problem
from .route import NoWayHome as _NoWayHome
from .route import Route, RouteSegment
from .route import way_home as _way_home
from .segments import Arc, Line, Segment, reversed_segments
from .spray import stamp_pump
from .work import Work, breaks, legs_estimate, on_line

__all__ = [
    "Application",
    "SortieLimits",
    "Sortie",
    "SortieJob",
    "SortieBuilder",
    "plan_sorties",
    "refill_point",
    "spray_totals",
    "lower_bound",
]

_EPS = 1e-6
_OVERHEAD_ITEMS = 6  # home, take-off, speed, pump off, return and a spare, besides the legs
_RETRIES = 8  # shrinking one sortie's budgets when its built route overshoots the estimate
_GROW = 3  # tries at a later break when a built sortie has time to spare
_NO_WAY_RETRIES = 64  # other breaks tried when the chosen one has no clear transit


@dataclass(frozen=True, slots=True)
class Application:
    """An application rate over a swath: litres follow the sprayed length.

    Flow while spraying is rate x swath x ground speed / 10,000 (L/s), so the litres of a
    sprayed length are rate x swath x length / 10,000, whatever the speed.
    """

    rate_l_ha: float
    swath_m: float

    def __post_init__(self) -> None:
        for name in ("rate_l_ha", "swath_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")

    def flow_l_s(self, speed_m_s: float) -> float:
        """Litres per second while spraying at ``speed_m_s``."""
        return self.rate_l_ha * self.swath_m * speed_m_s / 10_000.0

    def litres(self, sprayed_m: float) -> float:
        return self.rate_l_ha * self.swath_m * sprayed_m / 10_000.0


@dataclass(frozen=True, slots=True)
class SortieLimits:
    """What one sortie may use (None: no limit): litres (tank less reserve), seconds
    (endurance less reserve) and mission items (the autopilot's capacity)."""

    litres: float | None = None
    flight_time_s: float | None = None
    items: int | None = None
    pump_lead_m: float = 0.0  # at most this far the pump is commanded before the spray must switch (run-ins)
    chord_tol_m: float = 0.1  # for estimating how many waypoints an arc becomes
    pump_latency_s: float = 0.0  # the spray switches this long after the pump command
    pace: PaceLimits | None = None  # how the vehicle flies (default: ArduCopter's at the route's limits)

    def __post_init__(self) -> None:
        for name in ("litres", "flight_time_s", "items"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ValueError(f"{name} must be > 0 or None, got {v!r}")


@dataclass(frozen=True, slots=True)
class Sortie:
    """One sortie: a complete route from the refill point and back, and what it uses."""

    number: int  # from 1
    route: Route
    work_m: tuple[float, float]  # the stretch of the whole route it sprays (route distances)
    sprayed_m: float
    flight_time_s: float
    transit_m: float  # out and back, run-in included
    items: int | None  # the converter's count (None without a counter)

    @property
    def spraying_pieces(self) -> list[tuple[int, Segment]]:
        return [(r.pass_index or 0, r.segment) for r in self.route.segments if r.spraying]


@dataclass(frozen=True, slots=True)
class SortieJob:
    sorties: tuple[Sortie, ...]
    lower_bound: int  # no split can use fewer sorties (litres and work time over the usable tank and endurance)
    refill: tuple[float, float]


def spray_totals(route: Route) -> float:
    """Metres of ``route`` along which spray reaches the ground."""
    return sum(r.segment.length_m for r in route.segments if r.spraying)


def lower_bound(work_time_s: float, litres: float | None, limits: SortieLimits) -> int:
    """No sortie plan can be shorter: total litres / usable tank, work time / usable endurance."""
    n = 1
    if limits.litres is not None and litres is not None:
        n = max(n, math.ceil(litres / limits.litres - 1e-9))
    if limits.flight_time_s is not None:
        n = max(n, math.ceil(work_time_s / limits.flight_time_s - 1e-9))
    return n


@dataclass
class _Budget:
    litres: float
    seconds: float
    items: float


class SortieBuilder:
    """Builds sorties of one spray-switched route: where they may end (the work's breaks), how one
    enters its first pass (``entry``: one run-in for splits and resumes) and the complete route of
    each (``build_span``); ``split`` cuts the whole job."""

    def __init__(
        self,
        route: Route,
        problem: Problem,
        refill: tuple[float, float],
        limits: SortieLimits,
        application: Application | None,
        count_items: Callable[[Route], int] | None,
    ) -> None:
        self.route, self.problem, self.refill, self.limits = route, problem, refill, limits
        self.app = application
        self.count_items = count_items
        self.pace = limits.pace or PaceLimits(route.limits.max_lateral_accel_m_s2, chord_tol_m=limits.chord_tol_m)
        self.work = Work(route, limits.chord_tol_m, self.pace)
        v, a = route.limits.speed_m_s, route.limits.max_accel_m_s2
        # on the line long enough to settle at cruise speed (as if from rest) with the pump's lead on top
        self.run_in_m = v * v / (2.0 * a) + limits.pump_lead_m
        self.passes = {pp.pass_.index: pp.pass_ for pp in route.plan.passes}
        self.breaks = breaks(self.work, self.run_in_m, self.passes)
        self.banned = np.zeros(len(self.breaks.at), dtype=bool)  # breaks with no clear way home
        self.turn_m = math.pi * route.limits.turn_radius_m
        # two transits of about a half turn each way and a line (an estimate: the built sortie is counted)
        half_turn = Arc((0.0, 0.0), route.limits.turn_radius_m, 0.0, math.pi)
        self.transit_items = 2.0 * (legs_estimate(half_turn, limits.chord_tol_m) + 2)
        # what the transits' turns, the climb and the descent add to their lengths at cruise speed
        line = Line(half_turn.end, (half_turn.end[0], half_turn.end[1] - 10.0))  # on along the turn's end
        probe = [RouteSegment(half_turn, v, False, "transit"), RouteSegment(line, v, False, "transit")]
        turn_s = flown_time_s(probe, replace(self.pace, altitude_m=0.0))
        self.transit_extra_s = 2.0 * (turn_s - (half_turn.length_m + 10.0) / v) + self.pace.vertical_s
        # what every estimate reads at every break, taken once (the split asks hundreds of times)
        b, w = self.breaks, self.work
        self._sprayed_at, self._seconds_at, self._legs_at = w.sprayed(b.at), w.seconds(b.at), w.legs(b.at)
        self._back_m = np.hypot(b.xy[:, 0] - self.refill[0], b.xy[:, 1] - self.refill[1]) + self.turn_m

    def full(self) -> _Budget:
        lim = self.limits
        return _Budget(
            math.inf if lim.litres is None or self.app is None else lim.litres,
            math.inf if lim.flight_time_s is None else lim.flight_time_s,
            math.inf if lim.items is None or self.count_items is None else float(lim.items),
        )

    def _estimate_ok(self, s: float, s_xy: np.ndarray, mid: bool, budget: _Budget) -> np.ndarray:
        """Which breaks after ``s`` a sortie starting at ``s`` could end at, by estimate."""
        b, w = self.breaks, self.work
        after = b.at > s + _EPS
        ok = after & ~self.banned
        if math.isfinite(budget.litres):
            assert self.app is not None
            ok &= self.app.litres(self._sprayed_at - w.sprayed(np.array([s]))) <= budget.litres
        v = w.speed_m_s
        out_m = float(np.hypot(*(s_xy - np.asarray(self.refill)))) + self.turn_m + (self.run_in_m if mid else 0.0)
        if math.isfinite(budget.seconds):
            t = self._seconds_at - w.seconds(np.array([s])) + (out_m + self._back_m) / v + self.transit_extra_s
            ok &= t <= budget.seconds
        if math.isfinite(budget.items):
            ok &= self._legs_at - w.legs(np.array([s])) + _OVERHEAD_ITEMS + self.transit_items <= budget.items
        return ok

    def _furthest(self, s: float, s_xy: np.ndarray, mid: bool, budget: _Budget, pass_end: bool) -> int | None:
        ok = self._estimate_ok(s, s_xy, mid, budget)
        if pass_end:
            ok &= self.breaks.pass_end
        idx = np.flatnonzero(ok)
        return int(idx[-1]) if len(idx) else None

    def count_from(self, k: int) -> int:
        """Sorties a plain furthest-first split needs after break ``k`` (estimates only)."""
        n = 0
        b = self.breaks
        while b.at[k] < self.work.total_m - _EPS:
            s = float(b.next_at[k])
            if s >= self.work.total_m - _EPS:
                break
            j = self._furthest(s, b.next_xy[k], not bool(b.pass_end[k]), self.full(), False)
            if j is None:
                return 10**9
            k, n = j, n + 1
        return n

    def choose(self, s: float, s_xy: np.ndarray, mid: bool, budget: _Budget) -> int:
        """The break this sortie ends at: the last pass end it reaches unless that costs a sortie."""
        any_k = self._furthest(s, s_xy, mid, budget, False)
        if any_k is None:
            raise PlanningError(
                "a sortie cannot even reach the field and spray one metre within the tank, endurance and item "
                "limits (raise tank_l / flight_time_min, lower the reserves, or move the refill point)",
                key="[vehicle] flight_time_min",
            )
        if self.breaks.at[any_k] >= self.work.total_m - _EPS or self.breaks.pass_end[any_k]:
            return any_k
        end_k = self._furthest(s, s_xy, mid, budget, True)
        if end_k is not None and self.count_from(end_k) <= self.count_from(any_k):
            return end_k
        return any_k

    def build(self, number: int, s: float, k: int) -> Sortie:
        """The complete sortie from ``s`` to break ``k``."""
        return self.build_span(number, s, float(self.breaks.at[k]), int(self.breaks.pass_of[k]))

    def entry(self, s: float) -> tuple[int, float]:
        """Where a sortie whose spray starts at work distance ``s`` enters the pass: the piece at ``s``,
        and the work distance it joins the route at. At a pass start that is ``s`` itself; inside a
        pass it is the run-in before ``s`` when that point lies on the pass's own line (where every
        split inside a pass is), else the pass's start: the route's own pieces from there to ``s``
        are flown with the spray off, at their planned speeds, so the aircraft is at speed, on the
        line, with the pump on at ``s``."""
        w = self.work
        k = w.piece_at(s + _EPS)
        lo = self._pass_span(s + _EPS)[0]
        if s - lo <= _EPS:
            return k, s
        d = s - self.run_in_m
        if d >= lo - _EPS:
            j = w.piece_at(max(d, lo) + _EPS)
            if on_line(w.pieces[j], self.passes) and w.pieces[j].pass_index == w.pieces[k].pass_index:
                return k, max(d, lo)
        return k, lo

    def build_span(self, number: int, s: float, e: float, end_on: int) -> Sortie:
        """The complete sortie spraying the work from ``s`` to ``e`` (``end_on``: the piece it ends on),
        entered as ``entry`` says."""
        w = self.work
        s_on, entry_d = self.entry(s)
        start_pass = self._pass(w.pieces[s_on])
        run_in = self._dry(entry_d, s)
        body = w.cut(s, e)
        out, lead_in = self._way_out(entry_d, start_pass)
        back, run_out = self._way_back(e, self._pass(w.pieces[end_on]))
        run_in = lead_in + run_in
        v = self.route.limits.speed_m_s
        pieces = [RouteSegment(sg, v, False, "transit") for sg in out]
        pieces += run_in + body + run_out + [RouteSegment(sg, v, False, "return") for sg in back]
        pieces = _with_pump_commands(pieces, self.limits.pump_latency_s, self.pace)
        order = tuple(dict.fromkeys(r.pass_index for r in body if r.pass_index is not None))
        sortie_route = replace(self.route, segments=tuple(pieces), pass_order=order, home=self.refill)
        transit = sum(sg.length_m for sg in out + back) + sum(r.segment.length_m for r in run_in + run_out)
        return Sortie(
            number=number,
            route=sortie_route,
            work_m=(s, e),
            sprayed_m=spray_totals(sortie_route),
            flight_time_s=flown_time_s(pieces, self.pace),
            transit_m=transit,
            items=None if self.count_items is None else self.count_items(sortie_route),
        )

    def _pass_span(self, d: float) -> tuple[float, float]:
        """Route distances where the pass at ``d`` starts and ends."""
        w = self.work
        k = int(np.clip(np.searchsorted(w.starts, d, side="right") - 1, 0, len(w.pieces) - 1))
        idx = w.pieces[k].pass_index
        lo = hi = k
        while lo > 0 and w.pieces[lo - 1].kind == "pass" and w.pieces[lo - 1].pass_index == idx:
            lo -= 1
        while hi + 1 < len(w.pieces) and w.pieces[hi + 1].kind == "pass" and w.pieces[hi + 1].pass_index == idx:
            hi += 1
        return float(w.starts[lo]), float(w.starts[hi + 1])

    def _dry(self, a: float, b: float) -> list[RouteSegment]:
        """The route's own pieces from ``a`` to ``b``, flown with the spray off."""
        return [r.sprayed(False, r.pump_on) for r in self.work.cut(a, b)] if b > a + _EPS else []

    def _xy(self, d: float) -> tuple[float, float]:
        x, y = self.work.points(np.array([d]))[0]
        return float(x), float(y)

    def _way_out(self, d: float, p: Pass) -> tuple[list[Segment], list[RouteSegment]]:
        """From the refill point to route distance ``d`` on pass ``p``, arriving along the pass: straight
        there when clear, else to the pass's start and along the route's own pass (spray off), else
        to the pass before it and along the route's own turn from there (spray off)."""
        try:
            return reversed_segments(self._home(self._xy(d), p.reversed())), []
        except PlanningError:
            start = self._pass_span(d)[0]
            try:
                return reversed_segments(self._home(self._xy(start), p.reversed())), self._dry(start, d)
            except PlanningError:
                k = self.work.piece_at(start - _EPS)  # the turn into this pass
                before = self._pass_span(float(self.work.starts[k]) - _EPS)
                if start <= _EPS or self.work.pieces[self.work.piece_at(before[1] - _EPS)].kind != "pass":
                    raise
                prev = self._pass(self.work.pieces[self.work.piece_at(before[1] - _EPS)])
                return reversed_segments(self._home(self._xy(before[1]), prev.reversed())), self._dry(before[1], d)

    def _way_back(self, d: float, p: Pass) -> tuple[list[Segment], list[RouteSegment]]:
        """From route distance ``d`` on pass ``p`` to the refill point. Inside a pass, on along it
        (spray off) for a run-out as long as the run-in first, so that the turn home, which swings
        the boom forward, starts after the spray has stopped; straight home from there when clear,
        else from ``d``, else from the pass's end."""
        end = self._pass_span(d - _EPS)[1]  # the pass ``d`` is on (at its end: none after it)
        out = min(d + self.run_in_m, end) if d < end - _EPS else d
        for leave in (out, d):
            try:
                return self._home(self._xy(leave), p), self._dry(d, leave)
            except PlanningError:
                pass
        return self._home(self._xy(end), p), self._dry(d, end)

    def _pass(self, r: RouteSegment) -> Pass:
        return self.passes[r.pass_index or 0]

    def _home(self, xy: tuple[float, ...], heading_of: Pass) -> list[Segment]:
        try:
            return _way_home((xy[0], xy[1]), heading_of, self.refill, self.problem, self.route.limits.turn_radius_m)
        except _NoWayHome as exc:
            raise PlanningError(f"sortie transit: {exc}", key="[mission] refill") from None

    def fits(self, sortie: Sortie) -> _Budget:
        """How far over each limit the built sortie is (<= 0 everywhere: it fits)."""
        full = self.full()
        litres = 0.0 if self.app is None else self.app.litres(sortie.sprayed_m)
        items = 0.0 if sortie.items is None else float(sortie.items)
        return _Budget(litres - full.litres, sortie.flight_time_s - full.seconds, items - full.items)

    def split(self) -> tuple[Sortie, ...]:
        b, w = self.breaks, self.work
        out: list[Sortie] = []
        s, mid = 0.0, False
        s_xy = w.points(np.array([0.0]))[0]
        while s < w.total_m - _EPS:
            budget = self.full()
            failed: PlanningError | None = None
            for _ in range(_RETRIES + _NO_WAY_RETRIES):
                k = self.choose(s, s_xy, mid, budget)
                try:
                    sortie = self.build(len(out) + 1, s, k)
                except PlanningError as exc:  # no clear transit from or to this break: another one
                    self.banned[k], failed = True, exc
                    continue
                over = self.fits(sortie)
                if over.litres <= 1e-9 and over.seconds <= 1e-9 and over.items <= 0:
                    break
                budget = _Budget(
                    budget.litres - max(0.0, over.litres) - 1e-6,
                    budget.seconds - max(0.0, over.seconds) - 0.5,
                    budget.items - max(0.0, over.items),
                )
            else:
                if failed is not None:
                    raise failed
                raise PlanningError(
                    f"sortie {len(out) + 1} does not fit its limits after {_RETRIES} tries "
                    f"({sortie.flight_time_s:.0f} s, {sortie.items} items)",
                    key="[vehicle]",
                )
            k, sortie = self._grow(s, s_xy, mid, budget, k, sortie)
            out.append(sortie)
            s, mid = float(b.next_at[k]), not bool(b.pass_end[k])
            s_xy = b.next_xy[k]
            if bool(b.pass_end[k]) and b.at[k] >= w.total_m - _EPS:
                break
        return tuple(out)

    def _grow(
        self, s: float, s_xy: np.ndarray, mid: bool, budget: _Budget, k: int, sortie: Sortie
    ) -> tuple[int, Sortie]:
        """The estimate is a little cautious (transits are guessed): while the built sortie has time
        to spare, a budget larger by the time left may reach a later break that still fits."""
        for _ in range(_GROW):
            spare = -self.fits(sortie).seconds
            if not math.isfinite(spare) or spare < 1.0:
                break
            wider = replace(budget, seconds=budget.seconds + spare)
            j = self.choose(s, s_xy, mid, wider)
            if j <= k:
                break
            try:
                longer = self.build(sortie.number, s, j)
            except PlanningError:
                break
            over = self.fits(longer)
            if over.litres > 1e-9 or over.seconds > 1e-9 or over.items > 0:
                break
            k, sortie, budget = j, longer, wider
        return k, sortie


def _with_pump_commands(pieces: list[RouteSegment], latency_s: float, pace: PaceLimits) -> list[RouteSegment]:
    """``pump_on`` from the spray: each switch commanded early by the pace flown there (``pump_commands``)."""
    starts = np.concatenate(([0.0], np.cumsum([r.segment.length_m for r in pieces])))
    flags = np.array([r.spraying for r in pieces] + [False])
    on = np.flatnonzero(flags[:-1] & ~np.concatenate(([False], flags[:-2])))
    off = np.flatnonzero(flags[:-1] & ~flags[1:])
    runs = [(float(starts[a]), float(starts[b + 1])) for a, b in zip(on, off)]
    return stamp_pump(pieces, pump_commands(pieces, runs, latency_s, pace))


def plan_sorties(
    route: Route,
    problem: Problem,
    limits: SortieLimits,
    *,
    refill: tuple[float, float] | None = None,
    application: Application | None = None,
    count_items: Callable[[Route], int] | None = None,
) -> SortieJob:
    """Split the spray-switched ``route`` into the fewest sorties within ``limits``.

    ``refill``: where every sortie takes off and lands (default the route's home); it must lie in
    the flight area. ``count_items``: the mission items a route becomes (the converter's count);
    without it items are not limited. Raises PlanningError when no split fits.
    """
    sp = SortieBuilder(route, problem, refill_point(route, problem, refill), limits, application, count_items)
    sorties = sp.split()
    litres = None if application is None else application.litres(float(sp.work.spray[-1]))
    return SortieJob(sorties, lower_bound(float(sp.work.time[-1]), litres, limits), sp.refill)


def refill_point(route: Route, problem: Problem, refill: tuple[float, float] | None) -> tuple[float, float]:
    refill = route.home if refill is None else refill
    if not problem.flight_area.buffer(1e-9).contains(Point(refill)):
        raise PlanningError(
            f"refill point {list(refill)} is outside the flight area (the field grown by its margin)",
            key="[mission] refill",
        )
    return refill
