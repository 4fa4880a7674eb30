"""The main job end to end, shared by every command: mission file -> route -> mission bundle -> checks."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .core.areas import AreaSummary, area_summary
from .core.coverage import Coverage, footprints, measure_coverage, target_area
from .core.planner import Problem
from .core.route import Route, plan_route
from .core.segments import Line
from .core.sorties import SortieJob, plan_sorties
from .core.spray import apply_spray_control
from .errors import InputError, PlanningError
from .mission.build import build_bundle
from .mission.bundle import MissionBundle
from .mission.convert import route_to_mission
from .mission.fence import FencePlan
from .mission.profiles import PROFILES
from .mission.sorties import SortieMission, sortie_missions
from .mission.validate import Checks, checks_from_fence
from .spec import MissionSpec, load_mission

__all__ = ["Planned", "Stages", "plan_mission", "coverage_of", "checks_for", "load_bundle"]


@dataclass(frozen=True, slots=True)
class Planned:
    """A planned mission: the route with its spray switching, its true coverage, and the MAVLink
    bundle when the file gives an origin."""

    spec: MissionSpec
    route: Route
    coverage: Coverage
    bundle: MissionBundle | None
    fence: FencePlan | None


def coverage_of(
    spec: MissionSpec,
    route: Route,
    target: BaseGeometry | None = None,
    problem: Problem | None = None,
    *,
    strips: bool = True,
) -> Coverage:
    """The swath coverage of ``route``'s spraying pieces over the field less zones and holes."""
    problem = problem or spec.problem()
    if target is None:
        target = target_area(problem.field, problem.zones, spec.hole_polygons())
    pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.spraying]
    nominal = None
    if strips:
        lines = [Line(pp.pass_.start, pp.pass_.end) for pp in route.plan.passes]
        polys = footprints(lines, problem.spray_radius_m)
        nominal = {pp.pass_.index: poly for pp, poly in zip(route.plan.passes, polys)}
    return measure_coverage(problem.field, target, pieces, problem.spray_radius_m, nominal)


class Stages:
    """The stages of one mission file, each computed once and shared by whoever asks again.

    Route (per method, search and turning), spray switching and coverage (per route and control
    mode) and the mission bundle (per sprayed route); a command runs only the stages it asks for.
    """

    def __init__(self, spec: MissionSpec) -> None:
        self.spec = spec
        self.problem = spec.problem()
        self._target: BaseGeometry | None = None
        self._routes: dict[tuple[str, str | None, str], Route] = {}
        self._sprayed: dict[tuple[int, str], tuple[Route, Coverage]] = {}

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
        """``route`` with its spray switching, and its true coverage."""
        control = self.spec.spray_control(spray_control)
        key = (id(route), control.mode)
        if key not in self._sprayed:
            pass_skip = None
            if control.mode == "section" and (id(route), "pass") in self._sprayed:
                pass_skip = self._sprayed[(id(route), "pass")][1].skip_area_m2
            p = self.problem
            out = apply_spray_control(route, p.field, self.target, p.spray_radius_m, control, pass_skip)
            self._sprayed[key] = (out, coverage_of(self.spec, out, self.target, p))
        return self._sprayed[key]

    def mission(self, route: Route) -> tuple[MissionBundle, FencePlan] | None:
        """The MAVLink bundle flying the sprayed ``route``; None when the file gives no origin."""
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
            spec.hole_polygons(),
        )

    def plan(
        self,
        method: str | None = None,
        search: str | None = None,
        turning: str | None = None,
        spray_control: str | None = None,
    ) -> Planned:
        """Route, spray switching, coverage and (with an origin) the mission bundle."""
        route, coverage = self.sprayed(self.route(method, search, turning), spray_control)
        built = self.mission(route)
        if built is None:
            return Planned(self.spec, route, coverage, None, None)
        return Planned(self.spec, route, coverage, *built)

    def sorties(self, route: Route) -> SortieJob | None:
        """The sprayed ``route`` split into sorties by tank, endurance and items; None when the
        file sets neither ``tank_l`` nor ``flight_time_min`` (one mission, as before)."""
        spec = self.spec
        if not spec.split_into_sorties:
            return None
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
        job = self.sorties(self.plan().route)
        if job is None:
            raise InputError(self.spec.source, "[vehicle] tank_l", "missing (--sortie needs tank_l or flight_time_min)")
        if not 1 <= number <= len(job.sorties):
            raise InputError(self.spec.source, "--sortie", f"expected 1 to {len(job.sorties)}, got {number}")
        return self.sortie_missions(replace(job, sorties=(job.sorties[number - 1],)))[0]

    def sortie_missions(self, job: SortieJob) -> tuple[SortieMission, ...]:
        """Each sortie's bundle, validated against the file's checks (none without an origin)."""
        checks = checks_for(self.spec) if self.spec.frame() is not None else None
        return sortie_missions(job, self.mission, checks)


def plan_mission(
    spec: MissionSpec,
    *,
    method: str | None = None,
    search: str | None = None,
    turning: str | None = None,
    spray_control: str | None = None,
) -> Planned:
    """Plan ``spec``; a plan that cannot be made is the mission file's fault (InputError, exit 2)."""
    return Stages(spec).plan(method, search, turning, spray_control)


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


def load_bundle(
    path: str, autopilot: str | None = None, sortie: int | None = None
) -> tuple[MissionBundle, Checks, MissionSpec | None]:
    """A bundle from a .plan, a .waypoints or a mission file (or one of its sorties), with the
    checks that file supports."""
    suffix = Path(path).suffix.lower()
    if sortie is not None and suffix != ".toml":
        raise InputError(path, "--sortie", "expected a mission file (.toml) to take a sortie of")
    if suffix == ".toml":
        spec = load_mission(path)
        if sortie is not None:
            m = Stages(spec).sortie(sortie)
            if m.bundle is None:
                raise InputError(path, "[mission] origin", "missing (needed to build the mission items)")
            return m.bundle, checks_for(spec), spec
        planned = plan_mission(spec)
        if planned.bundle is None:
            raise InputError(path, "[mission] origin", "missing (needed to build the mission items)")
        return planned.bundle, checks_for(spec), spec
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "file", f"cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    from .formats.qgc_plan import load_plan  # the readers load only when a file is read
    from .formats.waypoints import load_waypoints

    if suffix == ".plan":
        bundle = load_plan(text, path, PROFILES[autopilot] if autopilot else None)
    elif suffix == ".waypoints":
        bundle = load_waypoints(text, PROFILES[autopilot or "ardupilot"], path)
    else:
        raise InputError(path, "file", "expected a .plan, .waypoints or .toml file")
    return bundle, checks_from_fence(bundle), None
