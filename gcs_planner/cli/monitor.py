"""``gcs-plan monitor``: follow a flight's progress on a link; the job plan ``fly`` and ``monitor`` share."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ..errors import EXIT_OK, InputError, LinkTimeout

if TYPE_CHECKING:
    import numpy as np

    from ..mission.bundle import MissionBundle
    from ..mission.items import MissionItem
    from ..spec import MissionSpec
    from .progress import JobPlan

__all__ = ["TrackRecorder", "add_monitor_command", "cmd_monitor", "job_plan", "planned_flights", "pump_on_to"]


def add_monitor_command(sub: Any, link_args: Any) -> None:
    m = sub.add_parser("monitor", help="show a flight's progress: item, sortie, %% sprayed, litres left, ETA")
    m.add_argument("mission", nargs="?", help="the mission file flown (for sortie, %% sprayed, litres and ETA)")
    link_args(m)
    m.add_argument("--sortie", type=int, metavar="N", help="the sortie on the vehicle (default: found by item count)")
    m.add_argument("--until", type=float, default=86400.0, help="seconds to follow at most (default a day)")
    m.add_argument(
        "--track",
        metavar="FILE.csv",
        help="record the flown track (positions; spraying: the mission's pump on the leg flown, off from an RTL on)",
    )
    m.set_defaults(run=cmd_monitor)


def planned_flights(
    spec: MissionSpec, coverage: bool = True
) -> tuple[list[tuple[str, MissionBundle, float]], bool, Any]:
    """Each mission to fly in turn ((name, bundle, planned seconds)), whether the job is split into
    sorties, and the plan (``coverage``: measured now, as ``Stages.plan``'s); InputError without
    an origin."""
    from ..pipeline import Stages

    stages = Stages(spec)
    planned = stages.plan(coverage=coverage)
    if planned.bundle is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to build the mission items)")
    job = stages.sorties(planned.route)
    if job is None:
        from ..core.pace import flown_time_s

        flown_s = flown_time_s(planned.route.segments, spec.pace_limits())
        return [("mission", planned.bundle, flown_s)], False, planned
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
        flights, split, _ = planned_flights(spec, coverage=False)  # the plan's figures are not shown
        job = job_plan(spec, [b for _, b, _ in flights], split)
        if args.sortie is not None:
            if not split or not 1 <= args.sortie <= len(flights):
                n = len(flights) if split else 0
                raise InputError(args.mission, "--sortie", f"expected 1 to {n}, got {args.sortie}")
            sortie = args.sortie - 1
    elif args.sortie is not None:
        raise InputError("monitor", "--sortie", "needs the mission file (gcs-plan monitor MISSION.toml --sortie N)")
    elif args.track is not None:
        raise InputError("monitor", "--track", "needs the mission file (its pump items say when the spray is on)")
    out = ProgressOutput.auto(sys.stdout, args.json)
    tracker = Tracker(job, sortie)
    with _on_vehicle(args) as (link, vehicle):
        watched: Any = link
        if args.track is not None:
            pumps = [pump_on_to(b.mission, spec.vehicle.spray.on_pwm) for _, b, _ in flights]
            watched = TrackRecorder(link, vehicle.target, tracker, pumps)
        try:
            follow(watched, vehicle, tracker, out, args.until)
        except (KeyboardInterrupt, LinkTimeout):  # interrupted, or --until reached: not a failure
            out.end(tracker.state(link.now()), link.now())
        finally:
            if args.track is not None:
                watched.write(args.track)
    return EXIT_OK


def pump_on_to(items: Sequence[MissionItem], on_pwm: int) -> np.ndarray:
    """Per item ``k``: whether the mission's pump is on while the vehicle flies to ``k`` (its pump
    items before ``k`` switched it so)."""
    import numpy as np

    from ..mavlink.sim.flight import pump_switch

    on, out = False, np.zeros(len(items), dtype=bool)
    for k, it in enumerate(items):
        out[k] = on
        switch = pump_switch(it, on_pwm)
        on = on if switch is None else switch
    return out


class TrackRecorder:
    """A link that records each GLOBAL_POSITION_INT of ``target`` it reads as a track row (the
    columns ``fly --track`` writes). The GCS does not see the pump: ``spraying`` is the mission's
    pump state on the leg flown (MISSION_CURRENT), off once the vehicle is disarmed or turns for
    home (RTL mode, or a STATUSTEXT saying RTL); its positions are as frequent as the vehicle
    streams them."""

    def __init__(self, link: Any, target: tuple[int, int], tracker: Any, pumps: list[np.ndarray]) -> None:
        self.link, self.target, self.tracker, self.pumps = link, target, tracker, pumps
        self.rows: list[tuple[float, float, float, float, float, bool]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.link, name)

    def recv(self, timeout_s: float) -> Any:
        m = self.link.recv(timeout_s)
        if m is not None and m.get_type() == "GLOBAL_POSITION_INT":
            if (m.get_srcSystem(), m.get_srcComponent()) == self.target:
                self._record(m, self.link.now())
        return m

    def _record(self, m: Any, now_s: float) -> None:
        p = self.tracker.state(now_s)
        k = 0 if len(self.pumps) == 1 else (None if p.sortie is None else p.sortie - 1)
        pumps = None if k is None else self.pumps[k]
        on = (
            bool(pumps is not None and p.item is not None and 0 <= p.item < len(pumps) and pumps[p.item] and p.armed)
            and not p.rtl
        )
        speed = math.sqrt(m.vx**2 + m.vy**2 + m.vz**2) / 100.0
        self.rows.append((now_s, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1000.0, speed, on))

    def write(self, path: str) -> None:
        """The track CSV (atomically), times from the first row."""
        from ..fileio import write_text_atomic

        t0 = self.rows[0][0] if self.rows else 0.0
        lines = ["time_s,lat_deg,lon_deg,alt_m,speed_m_s,spraying"] + [
            f"{t - t0:.2f},{lat:.8f},{lon:.8f},{alt:.2f},{v:.2f},{int(on)}" for t, lat, lon, alt, v, on in self.rows
        ]
        write_text_atomic(path, "\n".join(lines) + "\n")
