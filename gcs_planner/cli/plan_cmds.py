"""The planning commands: plan, compare, export, validate."""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..core.route import STRATEGIES, Route
from ..errors import InputError, InputWarning, ValidationFailed
from ..fileio import write_text_atomic
from ..formats import EXPORTS
from ..mission.validate import Finding, validate_bundle
from ..pipeline import Planned, Stages, checks_for, plan_mission, sprayer_for
from ..report import PlanReport, comparison_rows, litres_report, sortie_report, turning_rows
from ..spec import MissionSpec, load_mission
from ..spec.reader import Reader
from ..spec.schema import key
from .render import comparison_table, coverage_table, job_summary, plan_summary, turning_table

if TYPE_CHECKING:
    from ..mission.sorties import SortieMission

__all__ = ["cmd_plan", "cmd_compare", "cmd_export"]


def _mission_files(planned: Planned, formats: tuple[str, ...] = EXPORTS) -> dict[str, str]:
    """The mission in each of ``formats`` (empty without an origin)."""
    b, spec = planned.bundle, planned.spec
    frame = spec.frame()
    if b is None or frame is None:
        return {}
    from ..formats.geojson import dump_geojson  # the writers load only when a file is written
    from ..formats.qgc_plan import dump_plan
    from ..formats.waypoints import dump_waypoints

    problem = spec.problem()
    dumps = {
        "plan": lambda: dump_plan(b),
        "waypoints": lambda: dump_waypoints(b),
        "geojson": lambda: dump_geojson(planned.route, frame, b, problem.field, problem.flight_area),
    }
    return {name: dumps[name]() for name in formats}


def _write_out(out_dir: str, files: dict[str, str]) -> None:
    target = Path(out_dir)
    if target.exists() and not target.is_dir():
        raise InputError(out_dir, "--out", "exists and is not a folder")
    target.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        write_text_atomic(target / name, text)


def _with_pass_angle(spec: MissionSpec, value: str | None) -> MissionSpec:
    """``spec`` with ``--pass-angle`` (degrees or "auto") in place of ``[field] pass_angle_deg``,
    checked by the key's own schema row."""
    if value is None:
        return spec
    raw: str | float = value
    try:
        raw = float(value)
    except ValueError:
        pass
    angle = Reader(spec.source).get({"pass_angle_deg": raw}, key("field", "pass_angle_deg"), "--pass-angle")
    return replace(spec, field=replace(spec.field, pass_angle_deg=angle))


def cmd_plan(args: argparse.Namespace) -> int:
    from .stage_lines import stage_line

    say = stage_line()  # one line per stage on a terminal's stderr, nothing when piped
    spec = _with_pass_angle(load_mission(args.mission), args.pass_angle)
    method = args.method or spec.planner.method
    t0 = time.perf_counter()
    stages = Stages(spec)
    say(f"planning {args.mission}: route, spray switching, coverage, mission items")
    planned = stages.plan(method, args.search, args.turning, args.spray_control)
    say("splitting into sorties" if spec.split_into_sorties else "validating")
    job = stages.sorties(planned.route)
    missions = stages.sortie_missions(job) if job is not None else ()
    elapsed = time.perf_counter() - t0
    optimal = None
    if args.check_optimal and method == "improved":
        exact = plan_mission(spec, method=method, search="exact", turning=planned.route.strategy, coverage=False)
        optimal = planned.route.plan.objective <= exact.route.plan.objective + 1e-12
    report = PlanReport(
        source=spec.source,
        route=planned.route,
        coverage=planned.coverage,
        spray_control=args.spray_control or spec.planner.spray_control,
        planning_time_s=elapsed,
        optimal=optimal,
        warnings=spec.warnings,
        pass_angle_deg=math.degrees(stages.problem.pass_angle_rad),
        angle_choice=stages.problem.angle_choice,
        areas=stages.areas(planned.route, planned.coverage),
        pace=spec.pace_limits(),
    ).to_json()
    if spec.field.headland_passes and spec.field.holes:
        report["headland_notes"].append("the holes get no headland rounds of their own (not implemented yet)")
    findings = []
    if planned.bundle is not None and planned.fence is not None:
        findings = validate_bundle(planned.bundle, checks_for(spec))
        report.update(
            {
                "mission_items": len(planned.bundle.mission),
                "fence_items": len(planned.bundle.fence),
                "rally_items": len(planned.bundle.rally),
                "fence_left_out": list(planned.fence.left_out),  # biggest risk first (mission.fence.RISK)
                "fence_inclusion_beyond_m": planned.fence.inclusion_beyond_m,
                "validation": [asdict(f) for f in findings],
            }
        )
    app = spec.application()
    if app is not None:
        report.update(litres_report(planned.route, app, report.get("flown_time_s")))
    sprayer = sprayer_for(spec, planned.route)
    if sprayer is not None:
        report["sprayer"] = sprayer.to_json()
        for problem in sprayer.problems:
            warnings.warn(f"{spec.source}: [spray] pump_max_l_min: {problem}", InputWarning, stacklevel=1)
    too_long = []
    if job is not None:
        report.update(sortie_report(job, missions, app))
        # the whole job beyond the autopilot's capacity is what the sorties are for: not an error
        too_long = [f for f in findings if f.check == "capacity" and f.mission_type == "mission"]
        findings = [f for f in findings if f not in too_long]
        report["whole_job_written"] = not too_long
    if args.plot:
        _picture(args.plot, planned, report)
    refused = bool(findings) and not args.force
    # the mission files are written only with --out, and not at all for a mission its own checks
    # reject or one beyond the autopilot's capacity (report.json says why; the sorties fly it)
    files = _mission_files(planned) if args.out and not (refused or too_long) else {}
    if args.out:
        names = {"plan": "mission.plan", "waypoints": "mission.waypoints", "geojson": "plan.geojson"}
        out = {names[k]: v for k, v in files.items()}
        out.update(_sortie_files(missions))
        out["report.json"] = json.dumps(report, indent=1) + "\n"
        _write_out(args.out, out)
        _picture(str(Path(args.out) / "plan.png"), planned, report)
    if args.json:
        print(json.dumps(report))
    else:
        print(plan_summary(report, [o.name for o in spec.obstacles]))
        if planned.bundle is None:
            print("  mission files    none: the mission file has no [mission] origin")
        if app is not None or job is not None or sprayer is not None:
            print(job_summary(report))
        for f in too_long:
            print(f"  whole job        not written ({f.message}): fly the sorties")
        for f in findings:
            print(f"  {'finding' if refused else 'warning'}          {f}")
        if args.out:
            mission_files = ["mission.plan", "mission.waypoints", "plan.geojson"] if files else []
            sortie_files = [f"{m.name}.plan/.waypoints" for m in missions if m.valid]
            if len(sortie_files) > 2:
                sortie_files = [f"{sortie_files[0]} ... {sortie_files[-1]}"]
            written = ["report.json", "plan.png", *mission_files, *sortie_files]
            print(f"  wrote            {args.out}/ ({', '.join(written)})")
    if refused:
        raise _rejected(spec.source, findings)
    bad = [m for m in missions if m.bundle is not None and m.findings]
    if bad:
        raise _rejected(f"{spec.source} {bad[0].name}", list(bad[0].findings))
    return 0


def _sortie_files(missions: tuple[SortieMission, ...]) -> dict[str, str]:
    """Each sortie the validator accepts as .plan and .waypoints; a rejected one is never written."""
    from ..formats.qgc_plan import dump_plan
    from ..formats.waypoints import dump_waypoints

    out = {}
    for m in missions:
        if m.valid and m.bundle is not None:
            out[f"{m.name}.plan"] = dump_plan(m.bundle)
            out[f"{m.name}.waypoints"] = dump_waypoints(m.bundle)
    return out


def _rejected(source: str, findings: list[Finding]) -> ValidationFailed:
    """The error for a mission that fails its own validation: no mission file is handed out."""
    return ValidationFailed(
        f"{source}: the planned mission fails validation ({len(findings)} finding(s), first: {findings[0]}); "
        "no mission file written (--force writes it anyway)",
        tuple(str(f) for f in findings),
    )


def _picture(path: str, planned: Planned, report: dict[str, object]) -> None:
    if Path(path).suffix.lower() not in (".png", ".svg"):
        raise InputError(path, "--plot", "expected a .png or .svg file name")
    from ..plot import plot_plan  # matplotlib loads only when a picture is wanted

    title = (
        f"{Path(str(report['mission'])).name}: L = {report['path_length_m']:.2f} m, "
        f"S = {report['overlap_skip_area_m2']:.2f} m², coverage {report['coverage_pct']:.2f} % "
        f"({report['spray_control']} spray control, {report['turning_strategy']} turns)"
    )
    plot_plan(path, planned.spec.problem(), planned.route, planned.coverage, title)


def cmd_compare(args: argparse.Namespace) -> int:
    from .stage_lines import stage_line

    say = stage_line()
    spec = load_mission(args.mission)
    stages = Stages(spec)
    # every turning strategy's improved route once: the table of strategies, and the pick of "auto"
    routes: dict[str, object] = {}
    for name in STRATEGIES:
        say(f"improved route, {name} turns")
        try:
            routes[name] = stages.route(method="improved", turning=name)
        except InputError as exc:
            routes[name] = exc.problem
    chosen = spec.planner.turning
    fitted = [r for r in routes.values() if isinstance(r, Route)]
    if chosen == "auto" and len(fitted) == len(routes):
        improved = min(fitted, key=lambda r: r.flight_time_s)  # as plan_route's "auto" picks
    else:
        improved = stages.route(method="improved")  # one strategy, or one fails: plan_route decides
    say("traditional route; coverage with pass and section control")
    traditional = stages.route(method="traditional", turning=improved.strategy)
    rows = comparison_rows(improved.plan, traditional.plan)
    cover = []
    for method, route in (("improved", improved), ("traditional", traditional)):
        for control in ("pass", "section"):
            sprayed, c = stages.sprayed(route, control)
            cover.append(
                {
                    "method": method,
                    "spray_control": control,
                    "path_length_m": sprayed.plan.path_length_m,
                    "overlap_skip_area_m2": sprayed.plan.overlap_skip_area_m2,
                    "skip_area_m2": c.skip_area_m2,
                    "overlap_area_m2": c.overlap_area_m2,
                    "outside_area_m2": c.outside_area_m2,
                    "coverage_pct": c.coverage_pct,
                }
            )
    turns = turning_rows(routes)  # type: ignore[arg-type]
    if args.json:
        print(json.dumps({"mission": spec.source, "methods": rows, "coverage": cover, "turning": turns}))
        return 0
    print(f"{spec.source}: improved vs traditional Dubins detours\n")
    print(comparison_table(rows))
    print("\ntrue coverage (swath footprint on the field less the zones)\n")
    print(coverage_table(cover))
    print(
        f"\nturning strategies (r_p = {spec.vehicle.spray_radius_m:g} m, "
        f"r_z = {spec.vehicle.limits().turn_radius_m:g} m)\n"
    )
    print(turning_table(turns))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    spec = load_mission(args.mission)
    if args.sortie is not None:
        stages = Stages(spec)
        m = stages.sortie(args.sortie)
        if m.bundle is None:
            raise InputError(spec.source, "[mission] origin", "missing (needed to export a mission in lat/lon)")
        if m.findings:  # never handed out, --force or not
            raise _rejected(f"{spec.source} {m.name}", list(m.findings))
        if args.format == "geojson":
            raise InputError(args.output, "--format", "expected plan or waypoints for a sortie")
        from ..formats.qgc_plan import dump_plan
        from ..formats.waypoints import dump_waypoints

        write_text_atomic(args.output, (dump_plan if args.format == "plan" else dump_waypoints)(m.bundle))
        print(f"wrote {args.output} ({m.name}, {len(m.bundle.mission)} mission items)")
        return 0
    planned = plan_mission(spec, coverage=False)  # the mission alone: no coverage measured
    files = _mission_files(planned, (args.format,))
    if not files or planned.bundle is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to export a mission in lat/lon)")
    findings = validate_bundle(planned.bundle, checks_for(spec))
    if findings and not args.force:
        raise _rejected(spec.source, findings)
    write_text_atomic(args.output, files[args.format])
    print(f"wrote {args.output}")
    return 0
