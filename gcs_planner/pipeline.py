"""The main job end to end, shared by every command: mission file -> route -> mission bundle -> checks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .core.coverage import Coverage, footprint, measure_coverage, target_area
from .core.route import Route, plan_route
from .core.segments import Line
from .core.spray import apply_spray_control
from .errors import InputError, PlanningError
from .formats.qgc_plan import load_plan
from .formats.waypoints import load_waypoints
from .mission.build import build_bundle
from .mission.bundle import MissionBundle
from .mission.fence import FencePlan
from .mission.profiles import PROFILES
from .mission.validate import Checks, checks_from_fence
from .spec import MissionSpec, load_mission

__all__ = ["Planned", "plan_mission", "coverage_of", "checks_for", "load_bundle"]


@dataclass(frozen=True, slots=True)
class Planned:
    """A planned mission: the route with its spray switching, its true coverage, and the MAVLink
    bundle when the file gives an origin."""

    spec: MissionSpec
    route: Route
    coverage: Coverage
    bundle: MissionBundle | None
    fence: FencePlan | None


def coverage_of(spec: MissionSpec, route: Route, target: BaseGeometry | None = None) -> Coverage:
    """The swath coverage of ``route``'s spraying pieces over the field less zones and holes."""
    problem = spec.problem()
    if target is None:
        target = target_area(problem.field, problem.zones, spec.hole_polygons())
    pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.spraying]
    strips = {
        pp.pass_.index: footprint(Line(pp.pass_.start, pp.pass_.end), problem.spray_radius_m)
        for pp in route.plan.passes
    }
    return measure_coverage(problem.field, target, pieces, problem.spray_radius_m, strips)


def plan_mission(
    spec: MissionSpec,
    *,
    method: str | None = None,
    search: str | None = None,
    turning: str | None = None,
    spray_control: str | None = None,
) -> Planned:
    """Plan ``spec``; a plan that cannot be made is the mission file's fault (InputError, exit 2)."""
    try:
        route = plan_route(
            spec.problem(),
            spec.vehicle.limits(),
            turning=turning or spec.planner.turning,
            method=method or spec.planner.method,
            search=spec.planner.strategy(search),
            home=spec.mission.home,
        )
    except PlanningError as exc:
        names = ", ".join(repr(n) for n in exc.obstacles)
        key = exc.key or (f"[[obstacles]] {names}" if names else "[field]")
        raise InputError(spec.source, key, str(exc)) from None
    problem = spec.problem()
    target = target_area(problem.field, problem.zones, spec.hole_polygons())
    route = apply_spray_control(route, problem.field, target, problem.spray_radius_m, spec.spray_control(spray_control))
    coverage = coverage_of(spec, route, target)
    frame = spec.frame()
    if frame is None:
        return Planned(spec, route, coverage, None, None)
    # The inclusion fence leaves room for the densified legs (chord tolerance) and the tracking error.
    slack = spec.mission.chord_tolerance_m + spec.vehicle.tracking_margin_m
    bundle, fence = build_bundle(
        route,
        frame,
        spec.profile(),
        spec.mission_settings(),
        spec.problem().flight_area.buffer(slack),
        spec.hole_polygons(),
    )
    return Planned(spec, route, coverage, bundle, fence)


def checks_for(spec: MissionSpec) -> Checks:
    """Checks from a mission file: its zones, holes, flight area and vehicle limits."""
    frame = spec.frame()
    if frame is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to check a mission in lat/lon)")
    problem = spec.problem()
    spray = spec.vehicle.spray
    return Checks(
        frame=frame,
        circles=tuple((z.name, z.center, z.radius_m) for z in problem.zones),
        exclusion_polygons=tuple(Polygon(h) for h in spec.field.holes),
        inclusion=problem.flight_area.buffer(spec.mission.chord_tolerance_m),  # legs may bulge this much
        max_altitude_m=spec.vehicle.max_altitude_m,
        limits=spec.vehicle.limits(),
        spray_pwm=(spray.on_pwm, spray.off_pwm) if spray.kind == "servo" else None,
    )


def load_bundle(path: str, autopilot: str | None = None) -> tuple[MissionBundle, Checks, MissionSpec | None]:
    """A bundle from a .plan, a .waypoints or a mission file, with the checks that file supports."""
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        spec = load_mission(path)
        planned = plan_mission(spec)
        if planned.bundle is None:
            raise InputError(path, "[mission] origin", "missing (needed to build the mission items)")
        return planned.bundle, checks_for(spec), spec
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "file", f"cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    if suffix == ".plan":
        bundle = load_plan(text, path, PROFILES[autopilot] if autopilot else None)
    elif suffix == ".waypoints":
        bundle = load_waypoints(text, PROFILES[autopilot or "ardupilot"], path)
    else:
        raise InputError(path, "file", "expected a .plan, .waypoints or .toml file")
    return bundle, checks_from_fence(bundle), None
