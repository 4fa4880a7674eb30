"""The main job end to end, shared by every command: mission file -> route -> mission bundle -> checks."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Generic, TypeVar

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .core.areas import AreaSummary, area_summary
from .core.coverage import Coverage, SharedFootprints, measure_coverage, target_area
from .core.modes import SprayMode
from .core.planner import Problem
from .core.route import Route, plan_route
from .core.segments import Line
from .core.spray import apply_spray_control
from .errors import InputError, PlanningError
from .heap import release_freed_memory
from .mission.build import build_bundle
from .mission.bundle import MissionBundle
from .mission.convert import route_to_mission
from .mission.fence import FencePlan
from .mission.validate import Checks
from .spec import MissionSpec

if TYPE_CHECKING:  # a split job, a resumed one and the sprayer's values load their modules when asked for
    from .core.resume import Resumed, SprayStop
    from .core.sorties import SortieJob
    from .mission.sorties import SortieMission
    from .mission.sprayer import SprayerParams

__all__ = [
    "Planned",
    "Resume",
    "Stages",
    "plan_mission",
    "coverage_of",
    "checks_for",
    "sprayer_for",
]


@dataclass(frozen=True, slots=True)
class Planned:
    """A planned mission: the route with its spray switching, the MAVLink bundle when the file
    gives an origin, and its true coverage (measured when first asked, if not before)."""

    spec: MissionSpec
    route: Route
    bundle: MissionBundle | None
    fence: FencePlan | None
    # ``Stages.coverage`` of the route (it keeps those stages, their target and routes, alive)
    measured: Callable[[], Coverage] = field(repr=False, compare=False)

    @property
    def coverage(self) -> Coverage:
        """The route's true coverage (``Stages.coverage``: once per route)."""
        return self.measured()


def coverage_of(
    spec: MissionSpec,
    route: Route,
    target: BaseGeometry | None = None,
    problem: Problem | None = None,
    *,
    strips: bool = True,
    shared: SharedFootprints | None = None,
) -> Coverage:
    """The swath coverage of ``route``'s spraying pieces over the field less zones and holes
    (``shared``: arc footprints spray control built)."""
    problem = problem or spec.problem()
    if target is None:
        target = target_area(problem.field, problem.zones, spec.hole_polygons())
    pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.spraying]
    nominal = None
    if strips:
        nominal = {pp.pass_.index: Line(pp.pass_.start, pp.pass_.end) for pp in route.plan.passes}
    return measure_coverage(problem.field, target, pieces, problem.spray_radius_m, nominal, shared)


@dataclass(frozen=True, slots=True)
class Resume:
    """A mission restarting an interrupted one: where the flown one stopped (item, metres flown and
    sprayed), the resumed sortie and its bundle, validated."""

    from_item: int | None  # None: the stop is from a flown track
    sortie: int | None  # the sortie that was flown (None: the whole job)
    flown_m: float
    sprayed_m: float
    resumed: Resumed
    mission: SortieMission
    by_position: bool = False  # the stop is the vehicle's position on the leg after the item
    stop: SprayStop | None = None  # the stop is the last sprayed point of a flown track
    unsure_m: float = 0.0  # spray on the leg after the item: the item cannot tell how much was sprayed


_T = TypeVar("_T")


class _PerRoute(Generic[_T]):
    """One stage's answer per route, found once. Keyed by the route's identity; each entry keeps
    its route, so an id is never reused for another route while its answer is held."""

    def __init__(self) -> None:
        self._held: dict[int, tuple[Route, _T]] = {}

    def get(self, route: Route, make: Callable[[Route], _T]) -> _T:
        """The answer for ``route``: ``make(route)`` the first time, the same object after."""
        held = self._held.get(id(route))
        if held is None or held[0] is not route:
            held = self._held[id(route)] = (route, make(route))
        return held[1]

    def peek(self, route: Route) -> _T | None:
        """The answer found for ``route`` so far, or None (also when the answer is None)."""
        held = self._held.get(id(route))
        return held[1] if held is not None and held[0] is route else None


class Stages:
    """The stages of one mission file, each computed once and shared by whoever asks again.

    Route (per method, search and turning), spray switching (per route and control mode), the
    coverage, the mission bundle and the split into sorties (per sprayed route) and each sortie's
    mission; a command runs only the stages it asks for.
    """

    def __init__(self, spec: MissionSpec) -> None:
        self.spec = spec
        self.problem = spec.problem()
        self._target: BaseGeometry | None = None
        self._routes: dict[tuple[str, str | None, str], Route] = {}
        self._switched: dict[str, _PerRoute[Route]] = {mode: _PerRoute() for mode in SprayMode}
        self._coverages: _PerRoute[Coverage] = _PerRoute()  # per sprayed route
        # the arc swaths spray control built for the route it gave last, while its coverage may be asked next
        self._swaths: tuple[Route, SharedFootprints] | None = None
        self._bundles: _PerRoute[tuple[MissionBundle, FencePlan] | None] = _PerRoute()
        self._jobs: _PerRoute[SortieJob | None] = _PerRoute()
        self._sortie: dict[int, SortieMission] = {}

    @property
    def target(self) -> BaseGeometry:
        """The field less the zones and holes."""
        if self._target is None:
            self._target = target_area(self.problem.field, self.problem.zones, self.spec.hole_polygons())
        return self._target

    def areas(self, route: Route, coverage: Coverage) -> AreaSummary:
        """The area lines of a sprayed ``route`` and its ``coverage``: field, kept out, target, coverage."""
        p = self.problem
        return area_summary(
            p.field,
            self.target,
            coverage,
            self.spec.obstacle_shapes(),
            p.zones,
            frozenset(i for i, z in enumerate(p.zones) if z.outline is not None),
            [r.segment for r in route.segments if r.spraying],
            pass_angle_rad=p.pass_angle_rad,
            spray_radius_m=p.spray_radius_m,
            turn_radius_m=p.turn_radius_m,
        )

    def route(self, method: str | None = None, search: str | None = None, turning: str | None = None) -> Route:
        """The planned route (no spray switching yet); a plan that cannot be made is the mission
        file's fault (InputError, exit 2)."""
        spec = self.spec
        key = (method or spec.planner.method, search, turning or spec.planner.turning)
        if key not in self._routes:
            try:
                self._routes[key] = plan_route(
                    self.problem,
                    spec.vehicle.limits(),
                    turning=key[2],
                    method=key[0],
                    search=spec.planner.strategy(search),
                    home=spec.mission.home,
                )
            except PlanningError as exc:
                names = ", ".join(repr(n) for n in exc.obstacles)
                where = exc.key or (f"[[obstacles]] {names}" if names else "[field]")
                raise InputError(spec.source, where, str(exc)) from None
        return self._routes[key]

    def sprayed(self, route: Route, spray_control: str | None = None) -> tuple[Route, Coverage]:
        """``route`` with its spray switching, and its true coverage (measured with the arc swaths
        spray control built, where both are new)."""
        out = self.switched(route, spray_control, coverage_next=True)
        return out, self.coverage(out)

    def switched(self, route: Route, spray_control: str | None = None, *, coverage_next: bool = False) -> Route:
        """``route`` with its spray switching; its coverage only when asked (``coverage``).
        ``coverage_next``: it is asked next, so the arc swaths spray control builds are kept for it."""
        control = self.spec.spray_control(spray_control)

        def switch(planned: Route) -> Route:
            pass_skip = None  # section's budget is a share of pass control's skip, where that is known
            if control.mode == "section":
                by_pass = self._switched[SprayMode.PASS].peek(planned)
                known = None if by_pass is None else self._coverages.peek(by_pass)
                pass_skip = None if known is None else known.skip_area_m2
            p = self.problem
            shared = SharedFootprints() if coverage_next else None
            out = apply_spray_control(planned, p.field, self.target, p.spray_radius_m, control, pass_skip, shared)
            self._swaths = None if shared is None else (out, shared)  # held for ``coverage``, asked next
            release_freed_memory()  # else the next stage's memory comes on top of what spray control freed
            return out

        return self._switched[control.mode].get(route, switch)

    def coverage(self, route: Route) -> Coverage:
        """The true coverage of a sprayed ``route`` (``switched``), measured once."""
        return self._coverages.get(route, self._measure)

    def _measure(self, route: Route) -> Coverage:
        held, self._swaths = self._swaths, None
        shared = held[1] if held is not None and held[0] is route else None
        del held
        out = coverage_of(self.spec, route, self.target, self.problem, shared=shared)
        del shared  # (its swaths freed before the trim, not after it)
        release_freed_memory()
        return out

    def mission(self, route: Route) -> tuple[MissionBundle, FencePlan] | None:
        """The MAVLink bundle flying the sprayed ``route``; None when the file gives no origin."""
        return self._bundles.get(route, self._build_mission)

    def _build_mission(self, route: Route) -> tuple[MissionBundle, FencePlan] | None:
        spec = self.spec
        frame = spec.frame()
        if frame is None:
            return None
        # The inclusion fence leaves room for the densified legs (chord tolerance) and the tracking error.
        slack = spec.mission.chord_tolerance_m + spec.vehicle.tracking_margin_m
        return build_bundle(
            route,
            frame,
            spec.profile(),
            spec.mission_settings(),
            self.problem.flight_area.buffer(slack),
            spec.mission.fence_tolerance_m,
            # every zone's outline lies this far beyond what it keeps out, or further (holes: the least)
            (spec.vehicle.tracking_margin_m + spec.vehicle.corner_allowance_m) / 2.0,
        )

    def plan(
        self,
        method: str | None = None,
        search: str | None = None,
        turning: str | None = None,
        spray_control: str | None = None,
        *,
        coverage: bool = True,
    ) -> Planned:
        """Route, spray switching, coverage and (with an origin) the mission bundle.

        ``coverage``: measure it now, before the mission (it shares spray control's arc swaths);
        else only if ``Planned.coverage`` is asked (a command that writes or checks the mission
        alone never measures it)."""
        planned = self.route(method, search, turning)
        route = self.sprayed(planned, spray_control)[0] if coverage else self.switched(planned, spray_control)
        built = self.mission(route)
        bundle, fence = (None, None) if built is None else built
        return Planned(self.spec, route, bundle, fence, functools.partial(self.coverage, route))

    def sorties(self, route: Route) -> SortieJob | None:
        """The sprayed ``route`` split into sorties by tank, endurance and items; None when the
        file sets neither ``tank_l`` nor ``flight_time_min`` (one mission, as before)."""
        return self._jobs.get(route, self._split)

    def _split(self, route: Route) -> SortieJob | None:
        spec = self.spec
        if not spec.split_into_sorties:
            return None
        from .core.sorties import plan_sorties

        if self.problem.headland_passes:  # the splitter cuts and resumes straight passes only
            raise InputError(
                spec.source,
                "[field] headland_passes",
                "not supported yet with tank_l or flight_time_min (sorties): expected 0 in a split job",
            )
        frame = spec.frame()
        profile, settings = spec.profile(), spec.mission_settings()

        def count(r: Route) -> int:
            assert frame is not None
            return len(route_to_mission(r, frame, profile, settings))

        refill = spec.mission.refill or route.home
        try:
            return plan_sorties(
                route,
                self.problem,
                spec.sortie_limits(profile.mission_capacity if frame is not None else None),
                refill=refill,
                application=spec.application(),
                count_items=count if frame is not None else None,
            )
        except PlanningError as exc:
            raise InputError(spec.source, exc.key or "[vehicle]", str(exc)) from None

    def sortie(self, number: int) -> SortieMission:
        """Sortie ``number`` (from 1) of the planned job, built and validated; InputError when none."""
        job = self.sorties(self.plan(coverage=False).route)
        if job is None:
            raise InputError(self.spec.source, "[vehicle] tank_l", "missing (--sortie needs tank_l or flight_time_min)")
        if not 1 <= number <= len(job.sorties):
            raise InputError(self.spec.source, "--sortie", f"expected 1 to {len(job.sorties)}, got {number}")
        if number not in self._sortie:
            self._sortie[number] = self.sortie_missions(replace(job, sorties=(job.sorties[number - 1],)))[0]
        return self._sortie[number]

    def resume(
        self,
        from_item: int | None,
        sortie: int | None = None,
        position: tuple[float, float] | None = None,
        runs: tuple[np.ndarray, float] | None = None,
    ) -> Resume:
        """The mission finishing the flown one (the whole job, or sortie ``sortie``) after it reached
        item ``from_item`` (and stopped at ``position``, lat/lon, when that lies on the leg after
        it), or after the flown track's spray-on ``runs`` (``track.spray_runs``: their ends and the
        track's step; ``from_item`` then unused): its spray from where the flown spray stopped, to
        that mission's end."""
        from .core.resume import resume_after, spray_stop
        from .core.sorties import SortieJob
        from .mission.sorties import sprayed_at_item

        spec = self.spec
        planned = self.plan(coverage=False)
        job = self.sorties(planned.route)
        if job is not None and sortie is None:
            raise InputError(
                spec.source, "--sortie", f"missing (the job is {len(job.sorties)} sorties: which one was flown?)"
            )
        flown = self.sortie(sortie) if sortie is not None else None
        bundle = planned.bundle if flown is None else flown.bundle
        frame = spec.frame()
        if bundle is None or frame is None:
            raise InputError(spec.source, "[mission] origin", "missing (needed to read the mission items)")
        route = planned.route if flown is None else flown.sortie.route
        tol = 0.5 + spec.mission.chord_tolerance_m
        stop, unsure, by_position = None, 0.0, False
        if runs is not None:
            try:  # each point within half the pass spacing (the spray radius) of its own pass
                # a switch-off's pump lead flown slowly ends the spray up to that lead early
                snap_m = runs[1] + spec.vehicle.speed_m_s * spec.vehicle.pump_latency_s
                stop = spray_stop(route, runs[0], tol, spec.vehicle.spray_radius_m, snap_m)
            except ValueError as exc:
                why = f"the spray flown is not on this mission's route: {exc}"
                raise InputError(spec.source, "--track", why) from None
            sprayed, flown_m = stop.sprayed_m, stop.flown_m
        else:
            if from_item is None:
                raise InputError(spec.source, "--from-item", "missing (expected --from-item N or --track FILE.csv)")
            try:
                sprayed, flown_m, by_position = sprayed_at_item(route, bundle.mission, frame, from_item, tol, position)
                if not by_position:
                    unsure = self._unsure(route, bundle, from_item, flown_m, sprayed, tol)
            except ValueError as exc:
                raise InputError(spec.source, "--from-item", str(exc)) from None
        profile, settings = spec.profile(), spec.mission_settings()

        def count(r: Route) -> int:
            return len(route_to_mission(r, frame, profile, settings))

        span = (0.0, None) if flown is None else flown.sortie.work_m
        try:
            resumed = resume_after(
                planned.route,
                self.problem,
                spec.sortie_limits(profile.mission_capacity),
                sprayed,
                start_m=span[0],
                end_m=span[1],
                number=sortie or 1,
                refill=spec.mission.refill or planned.route.home,
                application=spec.application(),
                count_items=count,
            )
        except PlanningError as exc:
            where = "the track" if stop is not None else f"item {from_item}"
            key = "--track" if stop is not None else exc.key or "--from-item"
            raise InputError(spec.source, key, f"{where}: {exc}") from None
        refill = resumed.sortie.route.home
        (mission,) = self.sortie_missions(SortieJob((resumed.sortie,), 1, refill))
        return Resume(from_item, sortie, flown_m, sprayed, resumed, mission, by_position, stop, unsure)

    def _unsure(
        self, route: Route, bundle: MissionBundle, seq: int, flown_m: float, sprayed: float, tol: float
    ) -> float:
        """Metres of spray on the leg after item ``seq`` (to the next waypoint): the item alone cannot
        tell how much of it was sprayed before the vehicle left the mission."""
        from .core.work import distances_along, sprayed_before

        items = bundle.mission
        later = [k for k in range(seq + 1, len(items)) if items[k].has_position]
        if not later:
            return 0.0
        frame = self.spec.frame()
        assert frame is not None
        it = items[later[0]]
        xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg)]))
        d = float(distances_along([r.segment for r in route.segments], xy, tol, flown_m)[0])
        return sprayed_before(route, d) - sprayed

    def sortie_missions(self, job: SortieJob) -> tuple[SortieMission, ...]:
        """Each sortie's bundle, validated against the file's checks (none without an origin)."""
        from .mission.sorties import sortie_missions

        checks = checks_for(self.spec) if self.spec.frame() is not None else None
        return sortie_missions(job, self.mission, checks)


def plan_mission(
    spec: MissionSpec,
    *,
    method: str | None = None,
    search: str | None = None,
    turning: str | None = None,
    spray_control: str | None = None,
    coverage: bool = True,
) -> Planned:
    """Plan ``spec``; a plan that cannot be made is the mission file's fault (InputError, exit 2).
    ``coverage``: as ``Stages.plan``'s."""
    return Stages(spec).plan(method, search, turning, spray_control, coverage=coverage)


def sprayer_for(spec: MissionSpec, route: Route) -> SprayerParams | None:
    """ArduPilot's AC_Sprayer values for the planned rate at the route's spraying speeds; None
    without ``[spray] pump_max_l_min`` or when the pump is not switched by DO_SPRAYER."""
    sp = spec.spray
    if sp.pump_max_l_min is None:
        return None
    if sp.rate_l_ha is None:
        raise InputError(spec.source, "[spray] pump_max_l_min", "needs [spray] rate_l_ha (the rate in L/ha)")
    if spec.mission.autopilot != "ardupilot" or spec.vehicle.spray.kind != "sprayer":
        return None
    from .mission.sprayer import sprayer_params

    speeds = [r.speed_m_s for r in route.segments if r.spraying and r.segment.length_m > 0]
    cruise = route.limits.speed_m_s
    slow, fast = (min(speeds), max(speeds)) if speeds else (cruise, cruise)
    return sprayer_params(
        sp.rate_l_ha,
        2.0 * spec.vehicle.spray_radius_m,
        sp.pump_max_l_min,
        (min(slow, cruise), cruise, max(fast, cruise)),
        sp.pump_min_pct,
        sp.spinner_pwm,
    )


def checks_for(spec: MissionSpec) -> Checks:
    """Checks from a mission file: its zones, holes, flight area and vehicle limits."""
    frame = spec.frame()
    if frame is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to check a mission in lat/lon)")
    problem = spec.problem()
    spray = spec.vehicle.spray
    return Checks(
        frame=frame,
        circles=tuple((z.name, z.center, z.radius_m) for z in problem.zones if z.outline is None),
        # polygon obstacles and holes by their grown outlines (each holds its hole)
        exclusion_polygons=tuple(Polygon(z.outline) for z in problem.zones if z.outline is not None),
        inclusion=problem.flight_area.buffer(spec.mission.chord_tolerance_m),  # legs may bulge this much
        max_altitude_m=spec.vehicle.max_altitude_m,
        limits=spec.vehicle.limits(),
        spray_pwm=(spray.on_pwm, spray.off_pwm) if spray.kind == "servo" else None,
    )
