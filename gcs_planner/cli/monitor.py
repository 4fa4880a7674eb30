"""``gcs-plan monitor``: follow a flight's progress on a link; the job plan ``fly`` and ``monitor`` share."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from ..errors import EXIT_OK, InputError, LinkTimeout

if TYPE_CHECKING:
    from ..mission.bundle import MissionBundle
    from ..spec import MissionSpec
    from .progress import JobPlan

__all__ = ["add_monitor_command", "cmd_monitor", "job_plan", "planned_flights"]


def add_monitor_command(sub: Any, link_args: Any) -> None:
    m = sub.add_parser("monitor", help="show a flight's progress: item, sortie, % sprayed, litres left, ETA")
    m.add_argument("mission", nargs="?", help="the mission file flown (for sortie, % sprayed, litres and ETA)")
    link_args(m)
    m.add_argument("--sortie", type=int, metavar="N", help="the sortie on the vehicle (default: found by item count)")
    m.add_argument("--until", type=float, default=86400.0, help="seconds to follow at most (default a day)")
    m.set_defaults(run=cmd_monitor)


def planned_flights(spec: MissionSpec) -> tuple[list[tuple[str, MissionBundle, float]], bool, Any]:
    """Each mission to fly in turn ((name, bundle, planned seconds)), whether the job is split into
    sorties, and the plan; InputError without an origin."""
    from ..pipeline import Stages

    stages = Stages(spec)
    planned = stages.plan()
    if planned.bundle is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to build the mission items)")
    job = stages.sorties(planned.route)
    if job is None:
        return [("mission", planned.bundle, planned.route.flight_time_s)], False, planned
    flights = [(m.name, m.bundle, m.sortie.flight_time_s) for m in stages.sortie_missions(job) if m.bundle is not None]
    return flights, True, planned


def job_plan(spec: MissionSpec, bundles: list[MissionBundle], split: bool) -> JobPlan:
    """The progress plan of ``bundles`` flown in turn, in the mission file's frame."""
    from .progress import JobPlan, MissionPlan

    frame = spec.frame()
    assert frame is not None  # planned_flights refuses a file without an origin
    app = spec.application()
    missions = tuple(
        MissionPlan.from_items(
            b.mission, frame, b.cruise_speed_m_s, spec.vehicle.spray.on_pwm, 1 if b.profile.home_at_seq0 else 0
        )
        for b in bundles
    )
    return JobPlan(
        frame,
        missions,
        split,
        litres_per_m=app.litres(1.0) if app is not None else 0.0,
        tank_l=spec.vehicle.tank_l,
        home_at_seq0=bundles[0].profile.home_at_seq0,
    )


def cmd_monitor(args: argparse.Namespace) -> int:
    from ..spec import load_mission
    from .link_cmds import _on_vehicle
    from .progress import Tracker
    from .progress_output import ProgressOutput, follow

    job = None
    sortie = None
    if args.mission:
        spec = load_mission(args.mission)
        flights, split, _ = planned_flights(spec)
        job = job_plan(spec, [b for _, b, _ in flights], split)
        if args.sortie is not None:
            if not split or not 1 <= args.sortie <= len(flights):
                n = len(flights) if split else 0
                raise InputError(args.mission, "--sortie", f"expected 1 to {n}, got {args.sortie}")
            sortie = args.sortie - 1
    elif args.sortie is not None:
        raise InputError("monitor", "--sortie", "needs the mission file (gcs-plan monitor MISSION.toml --sortie N)")
    out = ProgressOutput.auto(sys.stdout, args.json)
    tracker = Tracker(job, sortie)
    with _on_vehicle(args) as (link, vehicle):
        try:
            follow(link, vehicle, tracker, out, args.until)
        except (KeyboardInterrupt, LinkTimeout):  # interrupted, or --until reached: not a failure
            out.end(tracker.state(link.now()), link.now())
    return EXIT_OK
