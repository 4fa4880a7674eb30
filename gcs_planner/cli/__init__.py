"""The gcs-plan command line: argument parsing, output and exit codes, nothing else."""

from __future__ import annotations

import argparse
import gc
import importlib
import json
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from ..core.modes import Autopilot, Method, SearchName, SprayMode, Turning
from ..errors import EXIT_FAIL, GcsPlannerError, InputError, InputWarning
from ..formats import EXPORTS

__all__ = ["main", "console_main", "Parser"]


class Parser(argparse.ArgumentParser):
    """argparse with negative coordinates as values: ``--home -34.6,-60.5,0`` is a value, not an option.

    argparse (before 3.13) takes a word for an option unless it is a plain negative number; here
    any word starting with ``-`` and a digit (or ``-.`` and a digit) is a value, as no option of
    ours starts so. Subparsers inherit the class.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")


@dataclass(frozen=True, slots=True)
class _Later:
    """The command ``name`` of ``gcs_planner.cli.<module>``, imported only when it is the one run:
    the parser, ``--help`` and the link commands do not load the planning core."""

    module: str
    name: str

    def load(self) -> Callable[[argparse.Namespace], int]:
        command: Callable[[argparse.Namespace], int] = getattr(
            importlib.import_module(f".{self.module}", __package__), self.name
        )
        return command


def _choices(modes: type[StrEnum]) -> tuple[str, ...]:
    """A mode's names as argparse lists them in its errors (its members would show as reprs)."""
    return tuple(m.value for m in modes)


OFFLINE = ("plan", "compare", "export", "validate")  # the commands built here
LINKED = ("upload", "download", "clear", "sim", "fly", "monitor", "resume")  # link_cmds', monitor's, resume_cmd's


class _Unused:
    """A command's parser that is not built: what its arguments are added to."""

    def add_argument(self, *args: Any, **kwargs: Any) -> None:
        return None

    def set_defaults(self, **kwargs: Any) -> None:
        return None


class _Only:
    """The subcommands, building the parser of command ``name`` alone (argparse builds every
    command's parser up front; parsing a command line needs its own only)."""

    def __init__(self, sub: Any, name: str) -> None:
        self._sub, self._name = sub, name

    def add_parser(self, name: str, **kwargs: Any) -> Any:
        return self._sub.add_parser(name, **kwargs) if name == self._name else _Unused()


def _parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser. When ``argv`` starts with a command's name only that command is
    built (and the link commands' modules load only for theirs): it parses, helps and errs alike."""
    ap = Parser(prog="gcs-plan", description="Obstacle-avoiding spray-route planner for crop-protection drones.")
    first = next(iter(argv), None) if argv is not None else None
    only = first if first in OFFLINE + LINKED else None  # the command built alone, if any
    # built alone, its usage line (an unrecognised argument prints it) still names every command
    whole = ap.add_subparsers(
        dest="command", required=True, metavar="{" + ",".join(OFFLINE + LINKED) + "}" if only else None
    )
    sub: Any = _Only(whole, only) if only else whole
    p = sub.add_parser("plan", help="plan a mission file and print a summary")
    p.add_argument("mission", help="mission file (TOML)")
    p.add_argument("--out", metavar="DIR", help="write report.json, mission.plan, mission.waypoints, plan.geojson")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.add_argument("--method", choices=_choices(Method), help="override [planner] method")
    p.add_argument("--search", choices=_choices(SearchName), help="override [planner] search")
    p.add_argument("--turning", choices=_choices(Turning), help="override [planner] turning")
    p.add_argument("--spray-control", choices=_choices(SprayMode), help="override [planner] spray_control")
    p.add_argument("--pass-angle", metavar="auto|DEG", help='override [field] pass_angle_deg (degrees, or "auto")')
    p.add_argument("--plot", metavar="FILE.png|FILE.svg", help="draw the plan")
    p.add_argument(
        "--check-optimal", action="store_true", help="also run the exact solver and report whether the plan is optimal"
    )
    p.add_argument(
        "--force", action="store_true", help="write the mission files even when the planned mission fails validation"
    )
    p.set_defaults(run=_Later("plan_cmds", "cmd_plan"))
    c = sub.add_parser("compare", help="compare detour methods and turning strategies (the paper's tables)")
    c.add_argument("mission", help="mission file (TOML)")
    c.add_argument("--json", action="store_true", help="print the comparison as JSON on stdout")
    c.set_defaults(run=_Later("plan_cmds", "cmd_compare"))
    e = sub.add_parser("export", help="write one file of the planned mission")
    e.add_argument("mission", help="mission file (TOML)")
    e.add_argument("--format", required=True, choices=EXPORTS, help="file format")
    e.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write")
    e.add_argument("--force", action="store_true", help="write the file even when the mission fails validation")
    e.add_argument(
        "--sortie", type=int, metavar="N", help="export sortie N (from 1) of a job split by tank_l / flight_time_min"
    )
    e.set_defaults(run=_Later("plan_cmds", "cmd_export"))
    v = sub.add_parser("validate", help="dry-run checks of a mission (exit 0 valid, 1 findings, 2 unreadable)")
    v.add_argument("file", help="FILE.plan, FILE.waypoints or MISSION.toml")
    v.add_argument("--mission", metavar="MISSION.toml", help="check against this mission's zones, area and limits")
    v.add_argument(
        "--autopilot",
        choices=_choices(Autopilot),
        help="profile for a .waypoints file (default ardupilot) or to override a .plan's firmwareType",
    )
    v.add_argument("--json", action="store_true", help="print the findings as JSON")
    v.set_defaults(run=_Later("validate_cmd", "cmd_validate"))
    if only not in OFFLINE:
        from .link_cmds import add_link_commands
        from .resume_cmd import add_resume_command

        add_link_commands(sub)
        add_resume_command(sub)
    return ap


@contextmanager
def _warnings_on_stderr() -> Iterator[None]:
    """Input warnings raised anywhere below become one ``gcs-plan: warning:`` line each, once."""
    shown: set[str] = set()
    with warnings.catch_warnings():
        warnings.simplefilter("always", InputWarning)
        other = warnings.showwarning

        def show(message: Any, category: type[Warning], *rest: Any, **kw: Any) -> None:
            if not issubclass(category, InputWarning):
                other(message, category, *rest, **kw)
            elif str(message) not in shown:
                shown.add(str(message))
                print(f"gcs-plan: warning: {message}", file=sys.stderr)

        warnings.showwarning = show
        yield


def _report_error(args: argparse.Namespace, message: str, code: int, exc: Exception) -> int:
    """The one place errors are printed: a line on stderr, and with ``--json`` an object on stdout."""
    print(f"gcs-plan: error: {message}", file=sys.stderr)
    if getattr(args, "json", False):
        body: dict[str, Any] = {"ok": False, "error": message, "exit_code": code, "kind": type(exc).__name__}
        if isinstance(exc, InputError):
            body.update(source=exc.source, key=exc.key, problem=exc.problem)
        print(json.dumps(body))
    return code


def _one_blas_thread() -> None:
    """OpenBLAS runs one thread unless the user's environment says otherwise (before numpy loads).

    The planner's products are (N, 2) arrays by 2-vectors, which one thread does as fast; a second
    OpenBLAS thread, started on import and spinning after each product, cost `plan` 0.1 s of CPU
    and 10-20 ms of wall time on 2 cores (bench/pipeline.py --cases cli).
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gcs-plan`` console script; returns the exit code."""
    _one_blas_thread()
    try:
        args = _parser(sys.argv[1:] if argv is None else argv).parse_args(argv)
    except SystemExit as exc:  # argparse has printed its usage line and error (or the help)
        return exc.code if isinstance(exc.code, int) else EXIT_FAIL
    # a command's modules load here, outside the warnings block (the filters numpy sets on import stay)
    run: Any = args.run.load() if isinstance(args.run, _Later) else args.run
    with _warnings_on_stderr():
        try:
            return int(run(args))
        except GcsPlannerError as exc:
            return _report_error(args, str(exc), exc.exit_code, exc)
        except OSError as exc:
            return _report_error(args, f"{exc.filename or ''}: {exc.strerror or exc}", EXIT_FAIL, exc)


def console_main() -> int:
    """``main`` for a process that exits next (the ``gcs-plan`` script, ``python -m gcs_planner``).

    The objects alive are frozen out of the garbage collector first: the interpreter's last
    collections would walk all of them (numpy's, shapely's, pyproj's and ours) only to free memory
    the system takes back anyway, 25-30 ms of a 0.3 s `plan`. Exit handlers still run, and every
    file the commands write is closed before ``main`` returns.
    """
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(console_main())
