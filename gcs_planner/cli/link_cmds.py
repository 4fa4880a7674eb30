"""The commands that talk to an aircraft: upload, download, clear, sim, fly.

Nothing here imports pymavlink at module level: ``gcs-plan plan`` and the other offline commands
load this module to build the argument parser and must stay quick.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import EXIT_FAIL, EXIT_OK, GcsPlannerError, InputError, LinkError, ValidationFailed
from ..mission.profiles import PROFILES

if TYPE_CHECKING:
    from ..mavlink.link import Link
    from ..mavlink.protocol import Timing
    from ..mavlink.session import Vehicle

__all__ = ["add_link_commands"]

_TYPES = {"mission": 0, "fence": 1, "rally": 2}
_LINK_HINT = " (a reboot, a lost link, or a vehicle that requires MAVLink signing?)"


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


def _types(text: str) -> list[int]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in _TYPES]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of mission, fence, rally; got {text!r}")
    return [_TYPES[n] for n in names]


def add_link_commands(sub: Any) -> None:
    u = sub.add_parser("upload", help="validate, upload the file's mission/fence/rally, read them back and verify")
    u.add_argument("file", help="MISSION.toml, FILE.plan or FILE.waypoints")
    _link_args(u)
    u.add_argument("--attempts", type=int, default=3, help="whole uploads before giving up (default 3)")
    u.add_argument("--force", action="store_true", help="upload even when validation finds problems")
    u.add_argument("--sortie", type=int, metavar="N", help="upload sortie N of a mission file split into sorties")
    u.add_argument(
        "--autopilot",
        choices=tuple(PROFILES),
        help="profile of a .waypoints/.plan file (generic: any other MAVLink autopilot, e.g. MAVSDK's server)",
    )
    u.add_argument("--types", type=_types, help="only these of the file's types (e.g. mission)")
    u.add_argument("--clear-fence", action="store_true", help="also clear the vehicle's fence (the file has none)")
    u.add_argument("--clear-rally", action="store_true", help="also clear the vehicle's rally points")
    u.add_argument(
        "--set-params",
        action="store_true",
        help="also set ArduPilot's sprayer parameters (SPRAY_*) for [spray] rate_l_ha, each read back",
    )
    u.set_defaults(run=cmd_upload)
    d = sub.add_parser("download", help="read the vehicle's mission, fence and rally into a file")
    _link_args(d)
    d.add_argument("-o", "--output", required=True, metavar="FILE.plan|FILE.waypoints")
    d.set_defaults(run=cmd_download)
    c = sub.add_parser("clear", help="clear the vehicle's mission, fence and rally points")
    _link_args(c)
    c.add_argument("--types", type=_types, default=[0, 1, 2], help="which to clear (default mission,fence,rally)")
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
    f.add_argument("--tank-l", type=float, help="the simulator's tank (L), if not the file's: a failsafe RTL to resume")
    f.add_argument("--force", action="store_true", help="fly even when validation finds problems")
    f.set_defaults(run=cmd_fly)
    from .monitor import add_monitor_command

    add_monitor_command(sub, _link_args)


def _sim_args(s: argparse.ArgumentParser) -> None:
    s.add_argument("--autopilot", choices=tuple(PROFILES), default="ardupilot", help="whose habits it plays")
    s.add_argument("--system-id", type=int, default=1, help="its MAVLink system id (default 1)")
    s.add_argument("--capacity", type=int, help="mission items it takes (default: the profile's)")
    s.add_argument("--home", default="47.397742,8.545594,488", help="LAT,LON,ALT of home")
    s.add_argument("--speed", type=float, default=5.0, help="default speed m/s")
    s.add_argument("--lateral-accel", type=float, default=12.5, help="m/s^2: turn radius v^2 / this")
    s.add_argument("--boot-delay", type=float, default=2.0, help="s it refuses uploads after start (ArduPilot)")
    s.add_argument("--no-fence", action="store_true", help="a vehicle that keeps neither fence nor rally")
    s.add_argument("--mavlink1", choices=("port", "only"), help="speak MAVLink 1 (only: understand nothing else)")
    s.add_argument("--old-firmware", action="store_true", help="ignore mission_type (ArduPilot 3.x)")
    s.add_argument("--loss", type=float, default=0.0, help="probability a message is lost, each direction")
    s.add_argument("--duplicate", type=float, default=0.0)
    s.add_argument("--reorder", type=float, default=0.0)
    s.add_argument("--latency-ms", type=float, default=0.0)
    s.add_argument("--reboot-after-items", type=int)
    s.add_argument("--require-signing", metavar="KEY", help="accept only messages signed with this key")
    s.add_argument("--track", metavar="FILE.csv", help="write the flown track (time, lat, lon, alt, speed, spraying)")
    s.add_argument("--speedup", type=float, default=1.0, help="simulated seconds per real second")
    s.add_argument("--seed", type=int, default=0, help="seed of the fault injection")
    s.add_argument("--tank-l", type=float, help="spray tank litres (empty: RTL); default unlimited")
    s.add_argument("--battery-min", type=float, help="minutes in the air per battery (empty: RTL); default unlimited")
    s.add_argument("--rate-l-ha", type=float, default=0.0, help="application rate the pump sprays (L/ha)")
    s.add_argument("--swath", type=float, default=4.0, help="swath width m for --rate-l-ha (default 4)")


def _timing(args: argparse.Namespace) -> Timing:
    from ..mavlink.protocol import Timing

    if args.timeout <= 0 or args.retries < 0:
        raise InputError("--timeout/--retries", "value", "expected a timeout > 0 and retries >= 0")
    return Timing(args.timeout, args.retries)


def _json_errors(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """With ``--json``, an error is also printed as ``{"ok": false, "error": ...}`` on stdout; ``main``
    prints it on stderr and returns its exit code."""

    @functools.wraps(run)
    def wrapped(args: argparse.Namespace) -> int:
        try:
            return run(args)
        except GcsPlannerError as exc:
            if getattr(args, "json", False):
                extra = {"findings": list(exc.findings)} if isinstance(exc, ValidationFailed) else {}
                print(json.dumps({"ok": False, "error": str(exc), "exit_code": exc.exit_code, **extra}))
            raise

    return wrapped


@contextmanager
def _on_vehicle(args: argparse.Namespace) -> Iterator[tuple[Link, Vehicle]]:
    """The link and the one vehicle on it (closed afterwards); a link failure names likely causes."""
    from ..mavlink.link import Link, signing_key

    key = signing_key(args.signing_key) if args.signing_key else None
    with Link(args.port, baud=args.baud, key=key) as link:
        vehicle = link.find_vehicle(args.wait, args.target_system, args.target_component)
        try:
            yield link, vehicle
        except LinkError as exc:
            hint = _link_hint(vehicle)
            raise type(exc)(f"{exc}{hint}") from None


def _link_hint(vehicle: Vehicle) -> str:
    if vehicle.mavlink1:
        return (
            " (the vehicle speaks MAVLink 1 on this link: if it ignores MAVLink 2, set the port to MAVLink 2,"
            " ArduPilot: SERIALn_PROTOCOL = 2)"
        )
    return _LINK_HINT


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


def _upload(args: argparse.Namespace, bundle: Any, link: Link, vehicle: Vehicle) -> list[Any]:
    from ..errors import VehicleStateError
    from ..mavlink.upload import upload_bundle

    if vehicle.autopilot != bundle.profile.autopilot_id:
        hint = " (--autopilot generic for any other MAVLink autopilot)" if vehicle.autopilot not in (3, 12) else ""
        raise VehicleStateError(f"the vehicle is {vehicle.kind}, the mission is for {bundle.profile.name}{hint}")
    progress = _Progress(not args.json)
    try:
        return upload_bundle(
            link,
            vehicle,
            bundle,
            timing=_timing(args),
            attempts=args.attempts,
            progress=progress,
            types=set(args.types) if getattr(args, "types", None) else None,
            clear_fence=getattr(args, "clear_fence", False),
            clear_rally=getattr(args, "clear_rally", False),
        )
    finally:
        progress.end()


def _validated(bundle: Any, checks: Any, name: str, force: bool) -> None:
    from ..mission.validate import validate_bundle

    findings = validate_bundle(bundle, checks)
    if findings and not force:
        for f in findings:
            print(f"  {f}", file=sys.stderr)
        raise ValidationFailed(
            f"{name} does not validate ({len(findings)} finding(s)); not uploaded (--force to upload anyway)",
            tuple(str(f) for f in findings),
        )


@_json_errors
def cmd_upload(args: argparse.Namespace) -> int:
    from ..mission_source import load_job
    from .sprayer_params import param_json, param_lines, set_sprayer_params, sprayer_to_set

    bundle, checks, spec, route = load_job(args.file, args.autopilot, args.sortie)
    sprayer = sprayer_to_set(args, spec, route) if args.set_params else None
    _validated(bundle, checks, args.file, args.force)
    with _on_vehicle(args) as (link, vehicle):
        params = set_sprayer_params(args, sprayer, link, vehicle) if sprayer is not None else []
        reports = _upload(args, bundle, link, vehicle)
    untouched = [n for n, t in _TYPES.items() if t not in {_TYPES[r.mission_type] for r in reports}]
    result = {
        "ok": True,
        "verified": all(r.verified for r in reports),
        "file": args.file,
        "vehicle": asdict(vehicle),
        "types": [asdict(r) for r in reports],
        "untouched": untouched,
        "params": param_json(params),
    }
    if args.json:
        print(json.dumps(result))
    else:
        for line in param_lines(params):
            print(line)
        for r in reports:
            print(
                f"{r.mission_type:8s} {r.items:5d} items  verified"
                + (f" (attempt {r.attempts})" if r.attempts > 1 else "")
            )
            for note in r.notes:
                print(f"         {note}")
        for name in untouched:
            print(f"{name:8s}     -        not in the file: left as the vehicle has it")
        print(f"verified: the vehicle (system {vehicle.system}) holds {args.file} item for item")
    return EXIT_OK


@_json_errors
def cmd_download(args: argparse.Namespace) -> int:
    from ..fileio import write_text_atomic
    from ..formats.qgc_plan import dump_plan
    from ..formats.waypoints import dump_waypoints
    from ..mavlink.upload import download_bundle

    suffix = Path(args.output).suffix.lower()
    if suffix not in (".plan", ".waypoints"):
        raise InputError(args.output, "-o", "expected a .plan or .waypoints file name")
    with _on_vehicle(args) as (link, vehicle):
        profile = next((p for p in PROFILES.values() if p.autopilot_id == vehicle.autopilot), PROFILES["generic"])
        bundle, notes = download_bundle(link, vehicle, profile, timing=_timing(args))
    write_text_atomic(args.output, dump_plan(bundle) if suffix == ".plan" else dump_waypoints(bundle))
    counts = {"mission": len(bundle.mission), "fence": len(bundle.fence), "rally": len(bundle.rally)}
    if args.json:
        print(json.dumps({"ok": True, "file": args.output, "items": counts, "notes": list(notes)}))
    else:
        print(
            f"wrote {args.output}: {counts['mission']} mission, {counts['fence']} fence, {counts['rally']} rally items"
        )
        for n in notes:
            print(f"  {n}")
    return EXIT_OK


@_json_errors
def cmd_clear(args: argparse.Namespace) -> int:
    from ..mavlink.upload import clear_types

    with _on_vehicle(args) as (link, vehicle):
        cleared, notes = clear_types(link, vehicle, args.types, _timing(args))
    if args.json:
        print(json.dumps({"ok": True, "cleared": cleared, "notes": list(notes)}))
    else:
        print(f"cleared {', '.join(cleared) or 'nothing'}")
        for n in notes:
            print(f"  {n}")
    return EXIT_OK


def _home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError("--home", "value", f"expected LAT,LON,ALT, got {text!r}") from None
    return lat, lon, alt


def cmd_sim(args: argparse.Namespace) -> int:
    from ..mavlink.link import signing_key
    from ..mavlink.sim.runner import Faults, SimConfig, SimVehicle

    cfg = SimConfig(
        autopilot=args.autopilot,
        home=_home(args.home),
        mission_capacity=args.capacity,
        speed_m_s=args.speed,
        max_lateral_accel_m_s2=args.lateral_accel,
        speedup=args.speedup,
        track_path=args.track,
        signing_key=signing_key(args.require_signing) if args.require_signing else None,
        boot_s=args.boot_delay,
        system_id=args.system_id,
        fence=not args.no_fence,
        mavlink1=args.mavlink1,
        ignores_mission_type=args.old_firmware,
        tank_l=args.tank_l,
        battery_min=args.battery_min,
        litres_per_m=args.rate_l_ha * args.swath / 10_000.0,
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


@_json_errors
def cmd_fly(args: argparse.Namespace) -> int:
    from ..mavlink.commands import start_mission
    from ..mavlink.sim.runner import SimConfig, SimVehicle, free_udp_port
    from ..pipeline import checks_for
    from ..spec import load_mission
    from ..track import read_track, track_summary, zone_clearance
    from .monitor import job_plan, planned_flights
    from .progress import Tracker
    from .progress_output import ProgressOutput, follow

    spec = load_mission(args.mission)
    # a job split into sorties flies every sortie in turn (refilled at the refill point between)
    flights, split, planned = planned_flights(spec)
    checks = checks_for(spec)
    for name, b, _ in flights:
        _validated(b, checks, f"{args.mission} {name}" if split else args.mission, args.force)
    bundle = flights[0][1]
    sim = None
    track = args.track or str(Path(tempfile.mkdtemp(prefix="gcs-plan-")) / "track.csv")
    if args.port == "sim":
        port = free_udp_port()
        limits = spec.vehicle.limits()
        app = spec.application()
        v = spec.vehicle
        cfg = SimConfig(
            autopilot=bundle.profile.name,
            home=(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m),
            mission_capacity=spec.profile().mission_capacity,  # the file's [mission] limits, or the profile's
            speed_m_s=limits.speed_m_s,
            max_lateral_accel_m_s2=limits.max_lateral_accel_m_s2,
            speedup=args.speedup,
            track_path=track,
            boot_s=0.0,
            spray_on_pwm=v.spray.on_pwm,
            pump_latency_s=v.pump_latency_s,
            tank_l=v.tank_l if args.tank_l is None else args.tank_l,
            battery_min=v.flight_time_min,
            litres_per_m=app.litres(1.0) if app is not None else 0.0,
            flow_with_speed=v.spray.kind == "sprayer",
        )
        sim = SimVehicle(f"udpin:127.0.0.1:{port}", cfg).start()
        args = replace_ns(args, port=f"udpout:127.0.0.1:{port}", attempts=3)
    else:
        args = replace_ns(args, attempts=3)
    tracker = Tracker(job_plan(spec, [b for _, b, _ in flights], split))
    out = ProgressOutput.auto(sys.stderr, args.json)
    sorties_flown: list[str] = []
    ended_early: list[dict[str, Any]] = []
    verified = True
    try:
        with _on_vehicle(args) as (link, vehicle):
            _check_at_home(link, vehicle, bundle)
            for k, (name, b, flight_time_s) in enumerate(flights):
                reports = _upload(args, b, link, vehicle)
                verified = verified and all(r.verified for r in reports)
                tracker.start_mission(k)
                start_mission(link, vehicle)
                # wall time to wait: the planned flight (faster in the simulator), with room for climb,
                # landing and ArduCopter's pace on densified arcs (each short leg starts and ends near
                # rest: the paper mission flies in 4.4 times its planned time on SITL)
                pace = args.speedup if sim is not None else 1.0
                outcome = follow(link, vehicle, tracker, out, 60.0 + 8.0 * flight_time_s / pace)
                sorties_flown.append(name)
                if not outcome.completed:
                    why = outcome.texts[-1] if outcome.texts else "the vehicle disarmed before the mission's end"
                    ended_early.append({"mission": name, "last_item": outcome.last_item, "reason": why})
    finally:
        if sim is not None:
            sim.stop()
    summary: dict[str, Any] = {
        "ok": True,
        "complete": not ended_early,  # every mission flown to its last item (no failsafe RTL)
        "verified": verified,
        "items": {r.mission_type: r.items for r in reports},  # of the last mission flown
        "flown": sorties_flown,
        "ended_early": ended_early,
    }
    if sim is not None and Path(track).exists():
        flown = read_track(track)
        summary.update(track_summary(flown, spec))
        summary["zone_clearance"] = [c.to_json() for c in zone_clearance(flown, spec)]
        # a failsafe RTL climbs to RTL_ALT (15 m) and flies straight home: the zones it passes over
        summary["rtl_over_zones"] = [c.zone for c in zone_clearance(flown, spec, above=True) if c.clearance_m < 0]
        summary["track"] = track
        summary.update(_flown_litres(sim, summary, spec, planned))
    if args.json:
        print(json.dumps(summary))
    else:
        _print_flight(args, spec, planned, bundle, sim is not None, summary, track)
    return EXIT_OK if not ended_early else EXIT_FAIL  # a failsafe RTL left work undone


def _flown_litres(sim: Any, summary: dict[str, Any], spec: Any, planned: Any) -> dict[str, Any]:
    """Litres the simulated pump sprayed, per hectare of the target the flown swath covered, and the
    plan's own figure on the same terms (its litres over the target its swath covers)."""
    from ..core.sorties import spray_totals

    app = spec.application()
    if app is None:
        return {}
    litres = float(sim.flight.sprayed_l)
    ha = summary.get("covered_ha")
    cov = planned.coverage
    planned_ha = cov.target_m2 * cov.coverage_pct / 100.0 / 10_000.0
    return {
        "sprayed_l": round(litres, 3),
        "flown_l_ha": round(litres / ha, 3) if ha else None,
        "planned_l": round(app.litres(spray_totals(planned.route)), 3),
        "planned_l_ha": round(app.litres(spray_totals(planned.route)) / planned_ha, 3) if planned_ha > 0 else None,
        "rate_l_ha": spec.spray.rate_l_ha,
    }


def _print_flight(
    args: argparse.Namespace, spec: Any, planned: Any, bundle: Any, simulated: bool, summary: dict[str, Any], track: str
) -> None:
    from ..core.pace import flown_time_s

    sorties_flown = summary["flown"]
    where = "the built-in simulated autopilot" if simulated else args.port
    route = planned.route
    print(f"{args.mission}: {bundle.profile.name} mission flown on {where}")
    flown_s = flown_time_s(route.segments, spec.pace_limits())
    print(
        f"planned          {route.total_length_m:.1f} m, about {flown_s:.1f} s as flown "
        f"({route.flight_time_s:.1f} s at the commanded speeds), coverage {planned.coverage.coverage_pct:.1f} %"
    )
    print(f"uploaded and verified: {', '.join(f'{k} {v}' for k, v in summary['items'].items())} items")
    if len(sorties_flown) > 1:
        print(
            f"sorties          {len(sorties_flown)} flown in turn, each uploaded and verified "
            f"({sorties_flown[0]} ... {sorties_flown[-1]})"
        )
    for e in summary["ended_early"]:
        print(f"ENDED EARLY      {e['mission']} at item {e['last_item']}: {e['reason']}")
    if "flown_length_m" in summary:
        print(
            f"flown            {summary['flown_length_m']:.1f} m in {summary['flight_time_s']:.1f} s "
            f"(simulated), spraying {summary['sprayed_length_m']:.1f} m"
        )
        if summary.get("coverage_pct") is not None:
            print(f"coverage         {summary['coverage_pct']:.1f} % of the target (from the flown track)")
        if summary.get("sprayed_l") is not None:
            lha = summary.get("flown_l_ha")
            print(
                f"litres           {summary['sprayed_l']:.2f} L sprayed (planned {summary['planned_l']:.2f} L)"
                + (f", {lha:.2f} L/ha over the target covered" if lha else "")
                + f" (plan: {summary['planned_l_ha']:.2f} L/ha so counted; rate {summary['rate_l_ha']:g} L/ha"
                " of swath: the rest lands off the target or twice)"
            )
        if summary.get("rtl_over_zones"):
            print(
                f"RTL over zones   {', '.join(summary['rtl_over_zones'])} at RTL_ALT 15 m "
                "(a failsafe flies straight home: only obstacles lower than that let it)"
            )
        if summary.get("zone_clearance"):
            margin = spec.vehicle.tracking_margin_m
            print(f"flown clearance per zone (needs >= {margin:g} m, the tracking margin):")
            for c in summary["zone_clearance"]:
                flag = "" if c["clearance_m"] >= margin else "  BELOW THE MARGIN"
                print(
                    f"  {c['zone']:<8} {c['clearance_m']:+.3f} m at ({c['x_m']:.2f}, {c['y_m']:.2f}) "
                    f"t={c['t_s']:.1f} s{flag}"
                )
        print(f"track            {track}")


MAX_HOME_OFFSET_M = 50.0


def _check_at_home(link: Link, vehicle: Vehicle, bundle: Any) -> None:
    """Refuse to fly a mission planned for somewhere else than where the vehicle stands."""
    import numpy as np

    from ..geo import LocalFrame
    from ..mavlink.commands import vehicle_position

    here = vehicle_position(link, vehicle)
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
