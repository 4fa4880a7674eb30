"""The gcs-plan command line: argument parsing, output and exit codes, nothing else."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from ..core.route import STRATEGIES, TURNING, Route, plan_route
from ..errors import InputError, PlanningError
from ..fileio import write_text_atomic
from ..report import comparison_rows, route_report, turning_rows
from ..spec import MissionSpec, load_mission
from .render import comparison_table, plan_summary, turning_table

__all__ = ["main"]

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2
T = TypeVar("T")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="gcs-plan", description="Obstacle-avoiding spray-route planner for crop-protection drones."
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a mission file and print a summary")
    p.add_argument("mission", help="mission file (TOML)")
    p.add_argument("--out", metavar="DIR", help="write DIR/report.json")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.add_argument("--method", choices=("improved", "traditional"), help="override [planner] method")
    p.add_argument("--search", choices=("exact", "ga"), help="override [planner] search")
    p.add_argument("--turning", choices=TURNING, help="override [planner] turning")
    p.add_argument(
        "--check-optimal", action="store_true", help="also run the exact solver and report whether the plan is optimal"
    )
    c = sub.add_parser("compare", help="compare detour methods and turning strategies (the paper's tables)")
    c.add_argument("mission", help="mission file (TOML)")
    c.add_argument("--json", action="store_true", help="print the comparison as JSON on stdout")
    return ap


def _safely(spec: MissionSpec, fn: Callable[[], T]) -> T:
    """Run a planning step; a plan that cannot be made is the mission file's fault (exit 2)."""
    try:
        return fn()
    except PlanningError as exc:
        names = ", ".join(repr(n) for n in exc.obstacles)
        key = exc.key or (f"[[obstacles]] {names}" if names else "[field]")
        raise InputError(spec.source, key, str(exc)) from None


def _route(spec: MissionSpec, method: str, search: str | None = None, turning: str | None = None) -> Route:
    return _safely(
        spec,
        lambda: plan_route(
            spec.problem(),
            spec.vehicle.limits(),
            turning=turning or spec.planner.turning,
            method=method,
            search=spec.planner.strategy(search),
            home=spec.mission.home,
        ),
    )


def _write_out(out_dir: str, files: dict[str, str]) -> None:
    target = Path(out_dir)
    if target.exists() and not target.is_dir():
        raise InputError(out_dir, "--out", "exists and is not a folder")
    target.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        write_text_atomic(target / name, text)


def _cmd_plan(args: argparse.Namespace) -> int:
    spec = load_mission(args.mission)
    method = args.method or spec.planner.method
    t0 = time.perf_counter()
    route = _route(spec, method, args.search, args.turning)
    elapsed = time.perf_counter() - t0
    optimal = None
    if args.check_optimal and method == "improved":
        exact = _route(spec, method, "exact", route.strategy)
        optimal = route.plan.objective <= exact.plan.objective + 1e-12
    report = route_report(route, source=spec.source, planning_time_s=elapsed, optimal=optimal)
    if args.out:
        _write_out(args.out, {"report.json": json.dumps(report, indent=1) + "\n"})
    if args.json:
        print(json.dumps(report))
    else:
        print(plan_summary(report, [o.name for o in spec.obstacles]))
        if args.out:
            print(f"  wrote            {Path(args.out) / 'report.json'}")
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    spec = load_mission(args.mission)
    improved = _route(spec, "improved")
    traditional = _route(spec, "traditional", turning=improved.strategy)
    rows = comparison_rows(improved.plan, traditional.plan)
    routes: dict[str, Route | str] = {}
    for name in STRATEGIES:
        try:
            routes[name] = _route(spec, "improved", turning=name)
        except InputError as exc:
            routes[name] = exc.problem
    turns = turning_rows(routes)
    if args.json:
        print(json.dumps({"mission": spec.source, "methods": rows, "turning": turns}))
    else:
        print(f"{spec.source}: improved vs traditional Dubins detours\n")
        print(comparison_table(rows))
        print(
            f"\nturning strategies (r_p = {spec.vehicle.spray_radius_m:g} m, "
            f"r_z = {spec.vehicle.limits().turn_radius_m:g} m)\n"
        )
        print(turning_table(turns))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gcs-plan`` console script; returns the exit code."""
    args = _parser().parse_args(argv)
    handlers: dict[str, Any] = {"plan": _cmd_plan, "compare": _cmd_compare}
    try:
        return int(handlers[args.command](args))
    except InputError as exc:
        print(f"gcs-plan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"gcs-plan: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAIL


if __name__ == "__main__":
    sys.exit(main())
