"""The commands that talk to an aircraft: upload, download, clear, sim, fly."""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, LinkError, MissionRejected, VerifyMismatch
from ..fileio import write_text_atomic
from ..formats.qgc_plan import dump_plan
from ..formats.waypoints import dump_waypoints
from ..geo import LocalFrame
from ..mavlink.commands import start_mission, vehicle_position, wait_mission_end
from ..mavlink.link import Link, Vehicle, signing_key
from ..mavlink.protocol import TYPE_NAMES, Timing
from ..mavlink.sim.runner import Faults, SimConfig, SimVehicle, free_udp_port
from ..mavlink.upload import clear_items, download_bundle, upload_bundle
from ..mission.profiles import PROFILES
from ..mission.validate import validate_bundle
from ..pipeline import checks_for, load_bundle, plan_mission
from ..spec import load_mission
from ..track import read_track, track_summary

__all__ = ["add_link_commands"]

EXIT_OK, EXIT_REJECTED, EXIT_BAD_INPUT, EXIT_LINK = 0, 1, 2, 3


def _link_args(p: argparse.ArgumentParser, port_required: bool = True) -> None:
    p.add_argument(
        "--port",
        required=port_required,
        metavar="CONN",
        help="udp:HOST:PORT, udpin:, udpout:, tcp:HOST:PORT, tcpin:, or a serial device",
    )
    p.add_argument("--baud", type=int, default=57600, help="serial baud rate (default 57600)")
    p.add_argument("--target-system", type=int, help="the autopilot's system id, when several answer")
    p.add_argument("--target-component", type=int, help="the autopilot's component id")
    p.add_argument(
        "--signing-key", metavar="KEY", help="MAVLink 2 signing key: 64 hex digits, env:NAME, or a passphrase"
    )
    p.add_argument("--timeout", type=float, default=1.5, help="seconds to wait for each answer (default 1.5)")
    p.add_argument("--retries", type=int, default=5, help="resends before giving up (default 5)")
    p.add_argument("--wait", type=float, default=10.0, help="seconds to wait for the autopilot's heartbeat")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def add_link_commands(sub: Any) -> None:
    u = sub.add_parser("upload", help="validate, upload mission/fence/rally, read them back and verify")
    u.add_argument("file", help="MISSION.toml, FILE.plan or FILE.waypoints")
    _link_args(u)
    u.add_argument("--attempts", type=int, default=3, help="whole uploads before giving up (default 3)")
    u.add_argument("--force", action="store_true", help="upload even when validation finds problems")
    u.add_argument("--autopilot", choices=tuple(PROFILES), help="profile for a .waypoints file")
    u.set_defaults(run=cmd_upload)
    d = sub.add_parser("download", help="read the vehicle's mission, fence and rally into a file")
    _link_args(d)
    d.add_argument("-o", "--output", required=True, metavar="FILE.plan|FILE.waypoints")
    d.set_defaults(run=cmd_download)
    c = sub.add_parser("clear", help="clear the vehicle's mission, fence and rally points")
    _link_args(c)
    c.set_defaults(run=cmd_clear)
    s = sub.add_parser("sim", help="run the simulated autopilot until interrupted")
    s.add_argument("--port", default="udpin:127.0.0.1:14550", help="where to listen (default udpin:127.0.0.1:14550)")
    _sim_args(s)
    s.set_defaults(run=cmd_sim)
    f = sub.add_parser("fly", help="upload a mission and fly it to the end (--port sim: the built-in simulator)")
    f.add_argument("mission", help="mission file (TOML)")
    _link_args(f, port_required=False)
    f.set_defaults(port="sim")
    f.add_argument("--speedup", type=float, default=20.0, help="simulated time per real second (default 20)")
    f.add_argument("--track", metavar="FILE.csv", help="keep the simulator's flown track here")
    f.add_argument("--force", action="store_true", help="fly even when validation finds problems")
    f.set_defaults(run=cmd_fly)


def _sim_args(s: argparse.ArgumentParser) -> None:
    s.add_argument("--autopilot", choices=tuple(PROFILES), default="ardupilot")
    s.add_argument("--capacity", type=int, help="mission items it takes (default: the profile's)")
    s.add_argument("--home", default="47.397742,8.545594,488", help="LAT,LON,ALT of home")
    s.add_argument("--speed", type=float, default=5.0, help="default speed m/s")
    s.add_argument("--lateral-accel", type=float, default=12.5, help="m/s^2: turn radius v^2 / this")
    s.add_argument("--loss", type=float, default=0.0, help="probability a message is lost, each direction")
    s.add_argument("--duplicate", type=float, default=0.0)
    s.add_argument("--reorder", type=float, default=0.0)
    s.add_argument("--latency-ms", type=float, default=0.0)
    s.add_argument("--reboot-after-items", type=int)
    s.add_argument("--require-signing", metavar="KEY", help="accept only messages signed with this key")
    s.add_argument("--track", metavar="FILE.csv", help="write the flown track (time, lat, lon, alt, speed, spraying)")
    s.add_argument("--speedup", type=float, default=1.0, help="simulated seconds per real second")
    s.add_argument("--seed", type=int, default=0, help="seed of the fault injection")


def _timing(args: argparse.Namespace) -> Timing:
    if args.timeout <= 0 or args.retries < 0:
        raise InputError("--timeout/--retries", "value", "expected a timeout > 0 and retries >= 0")
    return Timing(args.timeout, args.retries)


def _connect(args: argparse.Namespace) -> tuple[Link, Vehicle]:
    key = signing_key(args.signing_key) if args.signing_key else None
    link = Link(args.port, baud=args.baud, key=key)
    try:
        vehicle = link.find_vehicle(args.wait, args.target_system, args.target_component)
    except LinkError:
        link.close()
        raise
    return link, vehicle


class _Progress:
    """A one-line progress bar on a terminal; silent otherwise."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self._last = ""

    def __call__(self, kind: str, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        width = 30
        fill = int(width * done / total)
        line = f"\r{kind:8s} [{'#' * fill}{'.' * (width - fill)}] {done}/{total}"
        if line != self._last:
            sys.stderr.write(line)
            sys.stderr.flush()
            self._last = line

    def end(self) -> None:
        if self.enabled and self._last:
            sys.stderr.write("\n")


def _on_vehicle(args: argparse.Namespace, work: Callable[[Link, Vehicle], Any], hint: str = "") -> tuple[int, Any]:
    """Connect, run ``work(link, vehicle)``; failures become the exit code (printed), else (0, result)."""
    try:
        link, vehicle = _connect(args)
    except LinkError as exc:
        return _fail(args, EXIT_LINK, str(exc)), None
    with link:
        try:
            return EXIT_OK, work(link, vehicle)
        except (MissionRejected, VerifyMismatch) as exc:
            return _fail(args, EXIT_REJECTED, str(exc)), None
        except LinkError as exc:
            return _fail(args, EXIT_LINK, f"{exc}{hint}"), None


def _fail(args: argparse.Namespace, code: int, message: str, **extra: Any) -> int:
    if getattr(args, "json", False):
        print(json.dumps({"ok": False, "error": message, **extra}))
    else:
        print(f"gcs-plan: error: {message}", file=sys.stderr)
    return code


def _upload(args: argparse.Namespace, bundle: Any, link: Link, vehicle: Vehicle) -> list[Any]:
    if vehicle.autopilot != bundle.profile.autopilot_id:
        kind = {3: "ArduPilot", 12: "PX4"}.get(vehicle.autopilot, f"autopilot {vehicle.autopilot}")
        raise InputError(args.port, "autopilot", f"the vehicle is {kind}, the mission is for {bundle.profile.name}")
    progress = _Progress(not args.json)
    try:
        return upload_bundle(
            link,
            (vehicle.system, vehicle.component),
            bundle,
            timing=_timing(args),
            attempts=args.attempts,
            progress=progress,
        )
    finally:
        progress.end()


def cmd_upload(args: argparse.Namespace) -> int:
    bundle, checks, _ = load_bundle(args.file, args.autopilot)
    findings = validate_bundle(bundle, checks)
    if findings and not args.force:
        for f in findings:
            print(f"  {f}", file=sys.stderr)
        return _fail(
            args,
            EXIT_REJECTED,
            f"{args.file} does not validate ({len(findings)} finding(s)); not uploaded (--force to upload anyway)",
            findings=[asdict(f) for f in findings],
        )
    code, done = _on_vehicle(
        args,
        lambda link, v: (v, _upload(args, bundle, link, v)),
        " (a reboot, a lost link, or a vehicle that requires MAVLink signing?)",
    )
    if code:
        return code
    vehicle, reports = done
    result = {
        "ok": True,
        "verified": all(r.verified for r in reports),
        "file": args.file,
        "vehicle": asdict(vehicle),
        "types": [asdict(r) for r in reports],
    }
    if args.json:
        print(json.dumps(result))
    else:
        for r in reports:
            print(
                f"{r.mission_type:8s} {r.items:5d} items  verified"
                + (f" (attempt {r.attempts})" if r.attempts > 1 else "")
            )
            for note in r.notes:
                print(f"         {note}")
        print(f"verified: the vehicle (system {vehicle.system}) holds {args.file} item for item")
    return EXIT_OK


def cmd_download(args: argparse.Namespace) -> int:
    suffix = Path(args.output).suffix.lower()
    if suffix not in (".plan", ".waypoints"):
        raise InputError(args.output, "-o", "expected a .plan or .waypoints file name")

    def work(link: Link, vehicle: Vehicle) -> Any:
        profile = next((p for p in PROFILES.values() if p.autopilot_id == vehicle.autopilot), PROFILES["ardupilot"])
        return download_bundle(link, (vehicle.system, vehicle.component), profile, timing=_timing(args))

    code, bundle = _on_vehicle(args, work)
    if code:
        return code
    write_text_atomic(args.output, dump_plan(bundle) if suffix == ".plan" else dump_waypoints(bundle))
    counts = {"mission": len(bundle.mission), "fence": len(bundle.fence), "rally": len(bundle.rally)}
    if args.json:
        print(json.dumps({"ok": True, "file": args.output, "items": counts}))
    else:
        print(
            f"wrote {args.output}: {counts['mission']} mission, {counts['fence']} fence, {counts['rally']} rally items"
        )
    return EXIT_OK


def cmd_clear(args: argparse.Namespace) -> int:
    def work(link: Link, vehicle: Vehicle) -> None:
        for t in (0, 1, 2):
            clear_items(link, (vehicle.system, vehicle.component), t, _timing(args))

    code, _ = _on_vehicle(args, work)
    if code:
        return code
    print(
        json.dumps({"ok": True, "cleared": list(TYPE_NAMES.values())}) if args.json else "cleared mission, fence, rally"
    )
    return EXIT_OK


def _home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError("--home", "value", f"expected LAT,LON,ALT, got {text!r}") from None
    return lat, lon, alt


def cmd_sim(args: argparse.Namespace) -> int:
    cfg = SimConfig(
        autopilot=args.autopilot,
        home=_home(args.home),
        mission_capacity=args.capacity,
        speed_m_s=args.speed,
        max_lateral_accel_m_s2=args.lateral_accel,
        speedup=args.speedup,
        track_path=args.track,
        signing_key=signing_key(args.require_signing) if args.require_signing else None,
    )
    faults = Faults(args.loss, args.duplicate, args.reorder, args.latency_ms, args.reboot_after_items, args.seed)
    sim = SimVehicle(args.port, cfg, faults).start()
    print(f"simulated {args.autopilot} copter on {args.port} (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        sim.stop()
    return EXIT_OK


def cmd_fly(args: argparse.Namespace) -> int:
    spec = load_mission(args.mission)
    planned = plan_mission(spec)
    if planned.bundle is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to build the mission items)")
    bundle, checks = planned.bundle, checks_for(spec)
    findings = validate_bundle(bundle, checks)
    if findings and not args.force:
        return _fail(
            args, EXIT_REJECTED, f"{args.mission} does not validate ({len(findings)} finding(s)): {findings[0]}"
        )
    sim = None
    track = args.track or str(Path(tempfile.mkdtemp(prefix="gcs-plan-")) / "track.csv")
    if args.port == "sim":
        port = free_udp_port()
        limits = spec.vehicle.limits()
        cfg = SimConfig(
            autopilot=bundle.profile.name,
            home=(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m),
            speed_m_s=limits.speed_m_s,
            max_lateral_accel_m_s2=limits.max_lateral_accel_m_s2,
            speedup=args.speedup,
            track_path=track,
            boot_s=0.0,
            spray_on_pwm=spec.vehicle.spray.on_pwm,
            pump_latency_s=spec.vehicle.pump_latency_s,
        )
        sim = SimVehicle(f"udpin:127.0.0.1:{port}", cfg).start()
        args = replace_ns(args, port=f"udpout:127.0.0.1:{port}", attempts=3)
    else:
        args = replace_ns(args, attempts=3)
    try:
        try:
            link, vehicle = _connect(args)
        except LinkError as exc:
            return _fail(args, EXIT_LINK, str(exc))
        with link:
            try:
                target = (vehicle.system, vehicle.component)
                _check_at_home(link, target, bundle)
                reports = _upload(args, bundle, link, vehicle)
                start_mission(link, target, vehicle.autopilot)
                # wall time to wait: the planned flight (faster in the simulator), with room for climb,
                # landing and a tracking slower than planned
                pace = args.speedup if sim is not None else 1.0
                wait_mission_end(link, target, timeout_s=60.0 + 3.0 * planned.route.flight_time_s / pace)
            except (MissionRejected, VerifyMismatch) as exc:
                return _fail(args, EXIT_REJECTED, str(exc))
            except LinkError as exc:
                return _fail(args, EXIT_LINK, str(exc))
    finally:
        if sim is not None:
            sim.stop()
    summary: dict[str, Any] = {
        "ok": True,
        "verified": all(r.verified for r in reports),
        "items": {r.mission_type: r.items for r in reports},
    }
    if sim is not None and Path(track).exists():
        summary.update(track_summary(read_track(track), spec))
        summary["track"] = track
    if args.json:
        print(json.dumps(summary))
    else:
        where = "the built-in simulated autopilot" if sim is not None else args.port
        route = planned.route
        print(f"{args.mission}: {bundle.profile.name} mission flown on {where}")
        print(
            f"planned          {route.total_length_m:.1f} m, about {route.flight_time_s:.1f} s, "
            f"coverage {planned.coverage.coverage_pct:.1f} %"
        )
        print(f"uploaded and verified: {', '.join(f'{k} {v}' for k, v in summary['items'].items())} items")
        if "flown_length_m" in summary:
            print(
                f"flown            {summary['flown_length_m']:.1f} m in {summary['flight_time_s']:.1f} s "
                f"(simulated), spraying {summary['sprayed_length_m']:.1f} m"
            )
            if summary.get("coverage_pct") is not None:
                print(f"coverage         {summary['coverage_pct']:.1f} % of the target (from the flown track)")
            print(f"track            {track}")
    return EXIT_OK


MAX_HOME_OFFSET_M = 50.0


def _check_at_home(link: Link, target: tuple[int, int], bundle: Any) -> None:
    """Refuse to fly a mission planned for somewhere else than where the vehicle stands."""
    here = vehicle_position(link, target)
    if here is None:
        raise LinkError("the vehicle sends no position (GLOBAL_POSITION_INT): not flying blind")
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    ((dx, dy),) = frame.to_local(np.array([here]))
    off = math.hypot(dx, dy)
    if off > MAX_HOME_OFFSET_M:
        raise InputError(
            "fly",
            "[mission] home",
            f"the vehicle is {off:.0f} m from the mission's take-off point "
            f"(more than {MAX_HOME_OFFSET_M:g} m): move it there, or plan with its position as home",
        )


def replace_ns(ns: argparse.Namespace, **changes: Any) -> argparse.Namespace:
    out = argparse.Namespace(**vars(ns))
    for k, v in changes.items():
        setattr(out, k, v)
    return out
