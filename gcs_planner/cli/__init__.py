"""The gcs-plan command line: argument parsing, output and exit codes, nothing else."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from ..core.route import TURNING
from ..errors import EXIT_FAIL, GcsPlannerError
from . import plan_cmds
from .link_cmds import add_link_commands

__all__ = ["main"]

def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="gcs-plan", description="Obstacle-avoiding spray-route planner for crop-protection drones."
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a mission file and print a summary")
    p.add_argument("mission", help="mission file (TOML)")
    p.add_argument("--out", metavar="DIR", help="write report.json, mission.plan, mission.waypoints, plan.geojson")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.add_argument("--method", choices=("improved", "traditional"), help="override [planner] method")
    p.add_argument("--search", choices=("exact", "ga"), help="override [planner] search")
    p.add_argument("--turning", choices=TURNING, help="override [planner] turning")
    p.add_argument("--spray-control", choices=("pass", "section"), help="override [planner] spray_control")
    p.add_argument("--plot", metavar="FILE.png|FILE.svg", help="draw the plan")
    p.add_argument(
        "--check-optimal", action="store_true", help="also run the exact solver and report whether the plan is optimal"
    )
    p.add_argument(
        "--force", action="store_true", help="write the mission files even when the planned mission fails validation"
    )
    p.set_defaults(run=plan_cmds.cmd_plan)
    c = sub.add_parser("compare", help="compare detour methods and turning strategies (the paper's tables)")
    c.add_argument("mission", help="mission file (TOML)")
    c.add_argument("--json", action="store_true", help="print the comparison as JSON on stdout")
    c.set_defaults(run=plan_cmds.cmd_compare)
    e = sub.add_parser("export", help="write one file of the planned mission")
    e.add_argument("mission", help="mission file (TOML)")
    e.add_argument("--format", required=True, choices=plan_cmds.EXPORTS, help="file format")
    e.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write")
    e.add_argument("--force", action="store_true", help="write the file even when the mission fails validation")
    e.set_defaults(run=plan_cmds.cmd_export)
    v = sub.add_parser("validate", help="dry-run checks of a mission (exit 0 valid, 1 findings, 2 unreadable)")
    v.add_argument("file", help="FILE.plan, FILE.waypoints or MISSION.toml")
    v.add_argument("--mission", metavar="MISSION.toml", help="check against this mission's zones, area and limits")
    v.add_argument(
        "--autopilot",
        choices=("ardupilot", "px4"),
        help="profile for a .waypoints file (default ardupilot) or to override a .plan's firmwareType",
    )
    v.add_argument("--json", action="store_true", help="print the findings as JSON")
    v.set_defaults(run=plan_cmds.cmd_validate)
    add_link_commands(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gcs-plan`` console script; returns the exit code."""
    args = _parser().parse_args(argv)
    run: Any = args.run
    try:
        return int(run(args))
    except GcsPlannerError as exc:
        print(f"gcs-plan: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        print(f"gcs-plan: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAIL


if __name__ == "__main__":
    sys.exit(main())
