"""``gcs-plan resume``: the mission that finishes an interrupted one, from an item number (offline)
or from what the vehicle reports (``--port``), validated, written and/or uploaded."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..errors import EXIT_OK, InputError, LinkError

__all__ = ["add_resume_command", "cmd_resume", "resume_on_vehicle", "track_runs"]


def add_resume_command(sub: Any) -> None:
    from .link_cmds import _link_args

    r = sub.add_parser(
        "resume",
        help="restart an interrupted mission where its spray stopped (offline --from-item N, or --port CONN)",
    )
    r.add_argument("mission", help="mission file (TOML) the interrupted mission was planned from")
    r.add_argument(
        "--from-item", type=int, metavar="N", help="the last item the vehicle reached (MISSION_ITEM_REACHED)"
    )
    r.add_argument(
        "--track",
        metavar="FILE.csv",
        help="the flown track (fly/sim/monitor --track): resume exactly where its spray stopped",
    )
    r.add_argument("--sortie", type=int, metavar="K", help="the sortie that was flown (a job split into sorties)")
    r.add_argument("--out", metavar="DIR", help="write resume.plan, resume.waypoints and resume.json here")
    r.add_argument("--force", action="store_true", help="write / upload even when the resumed mission fails validation")
    _link_args(r, port_required=False)
    r.add_argument("--attempts", type=int, default=3, help="whole uploads before giving up (default 3)")
    r.set_defaults(run=cmd_resume)


def _report(res: Any, app: Any, source: str) -> dict[str, Any]:
    from ..report import h_min

    s = res.resumed.sortie
    m = res.mission
    return {
        "ok": True,
        "file": source,
        "from_item": res.from_item,
        "sortie": res.sortie,
        "flown_m": res.flown_m,
        "stop_from": "track" if res.stop is not None else "position" if res.by_position else "item",
        "track_stop": None
        if res.stop is None
        else {
            "x_m": round(res.stop.x_m, 3),
            "y_m": round(res.stop.y_m, 3),
            "off_route_m": round(res.stop.off_m, 3),
            "at_switch_off": res.stop.snapped,
        },
        "unsure_m": res.unsure_m,
        "sprayed_before_m": res.sprayed_m,
        "resumes_at_work_m": res.resumed.at_m,
        "entry_work_m": res.resumed.entry_m,
        "run_in_m": res.resumed.at_m - res.resumed.entry_m,
        "passes": list(s.route.pass_order),
        "sprayed_m": s.sprayed_m,
        "litres": None if app is None else app.litres(s.sprayed_m),
        "sprayed_ha": None if app is None else s.sprayed_m * app.swath_m / 10_000.0,
        "flight_time_s": s.flight_time_s,
        "flight_time_h_min": h_min(s.flight_time_s),
        "transit_m": s.transit_m,
        "mission_items": None if m.bundle is None else len(m.bundle.mission),
        "over_limits": list(res.resumed.over),
        "valid": m.valid,
        "validation": [str(f) for f in m.findings],
    }


def cmd_resume(args: argparse.Namespace) -> int:
    from .link_cmds import _json_errors

    return _json_errors(_resume)(args)


def _resume(args: argparse.Namespace) -> int:
    from ..pipeline import Stages
    from ..spec import load_mission

    if args.from_item is None and args.port is None and args.track is None:
        raise InputError(
            "resume", "--from-item", "missing (expected --from-item N, --track FILE.csv, or --port CONN to ask)"
        )
    spec = load_mission(args.mission)
    stages = Stages(spec)
    if args.port is None:
        runs = None if args.track is None else track_runs(args.track, stages, args.sortie)
        res = stages.resume(args.from_item, args.sortie, runs=runs)
        return _finish(args, spec, res, None)
    from .link_cmds import _on_vehicle

    with _on_vehicle(args) as (link, vehicle):
        return resume_on_vehicle(args, stages, link, vehicle)


def resume_on_vehicle(args: argparse.Namespace, stages: Any, link: Any, vehicle: Any) -> int:
    """The online part over any transport (a real link, or the fake-clock loopback in tests): where
    the vehicle stopped (unless ``--from-item`` says), then the resumed mission, validated and uploaded."""
    from .link_cmds import replace_ns

    item, sortie = args.from_item, args.sortie
    if args.track is not None:  # where the spray stopped: the track; the sortie: the vehicle's mission
        if sortie is None:
            sortie = _flown_here(args, stages, link, vehicle)
        res = stages.resume(None, sortie, runs=track_runs(args.track, stages, sortie))
        return _finish(replace_ns(args, types=None), stages.spec, res, (link, vehicle))
    if item is None:
        from ..mavlink.commands import last_item_reached

        item = last_item_reached(link, vehicle, max(3.0, 2.0 * args.timeout))
        if item is None:
            raise LinkError("the vehicle reports neither MISSION_ITEM_REACHED nor MISSION_CURRENT: give --from-item N")
        sortie = _flown_here(args, stages, link, vehicle)
        from ..mavlink.commands import position_above_home

        where = position_above_home(link, vehicle)
        landed = where is not None and (where[2] is None or where[2] < 1.0)
        position = None if where is None or landed else (where[0], where[1])  # hovering where it stopped?
    else:
        position, landed = None, False
    res = stages.resume(item, sortie, position)
    if landed and res.unsure_m > 0.01:
        from ..errors import VehicleStateError

        raise VehicleStateError(
            f"the vehicle is on the ground and item {item} says only that "
            f"its spray stopped somewhere on the next {res.unsure_m:.1f} m: give --track FILE.csv (fly, sim or "
            f"monitor --track) for where it stopped, or --from-item {item} to spray that leg again"
        )
    return _finish(replace_ns(args, types=None), stages.spec, res, (link, vehicle))


def track_runs(path: str, stages: Any, sortie: int | None) -> tuple[Any, float]:
    """The spray-on runs of the flight in the track at ``path`` that flew the mission resumed (the
    whole job, or sortie ``sortie``), and the track's step: ``track.spray_runs``.

    A track of one flight is that flight; a track with one flight per sortie (``fly --track`` of a
    split job) gives sortie K's as the K-th; a whole job flown in several flights, the last."""
    from ..track import read_track, sortie_runs, spray_runs

    spec = stages.spec
    frame = spec.frame()
    if frame is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to place the track)")
    track = read_track(path)
    if not len(track.t_s):
        raise InputError(path, "rows", "expected the flown track's points, got none")
    xy = frame.to_local(track.latlon)
    flights = sortie_runs(track) or [slice(0, len(xy))]
    job = stages.sorties(stages.plan(coverage=False).route)
    if job is not None and sortie is None:
        n = len(job.sorties)
        raise InputError(spec.source, "--sortie", f"missing (the job is {n} sorties: which one was flown?)")
    if len(flights) == 1:
        flight = flights[0]
    elif job is None:
        flight = flights[-1]
    elif sortie is not None and len(flights) == len(job.sorties):
        flight = flights[sortie - 1]
    else:
        raise InputError(
            path,
            "flights",
            f"holds {len(flights)} flights and the job is {len(job.sorties)} sorties: expected one flight, "
            "or one per sortie with --sortie K",
        )
    return spray_runs(xy, track, flight, spec.vehicle.altitude_m + 1.0)


def _flown_here(args: argparse.Namespace, stages: Any, link: Any, vehicle: Any) -> int | None:
    """Which of the file's missions the vehicle holds (the whole job, or the sortie number): its item
    numbers mean something only for that one. VehicleStateError when it holds none of them."""
    from ..errors import VehicleStateError
    from ..mavlink.readback import compare_items
    from ..mavlink.upload import download_items
    from ..mission.items import MissionType
    from .link_cmds import _timing

    held, as_float = download_items(link, vehicle, MissionType.MISSION, _timing(args))
    planned = stages.plan(coverage=False)
    job = stages.sorties(planned.route)
    if job is None:
        candidates = [(None, planned.bundle)]
    elif args.sortie is not None:
        candidates = [(args.sortie, stages.sortie(args.sortie).bundle)]
    else:
        candidates = [(m.sortie.number, m.bundle) for m in stages.sortie_missions(job)]
    for number, bundle in candidates:
        if bundle is not None and not compare_items(
            list(bundle.mission), held, bundle.profile, MissionType.MISSION, as_float
        ):
            return number
    what = "its mission" if job is None else (f"sortie {args.sortie}" if args.sortie else "any of its sorties")
    raise VehicleStateError(
        f"the vehicle holds a mission of {len(held)} items that is not {stages.spec.source}'s {what}: "
        "its item numbers say nothing about this plan (give --from-item N and --sortie K if you know them)"
    )


def _finish(args: argparse.Namespace, spec: Any, res: Any, online: tuple[Any, Any] | None) -> int:
    from ..errors import ValidationFailed
    from .link_cmds import _upload

    m = res.mission
    report = _report(res, spec.application(), spec.source)
    refused = bool(m.findings) and not args.force
    files: dict[str, str] = {}
    if args.out and not refused and m.bundle is not None:
        from ..formats.qgc_plan import dump_plan
        from ..formats.waypoints import dump_waypoints

        files = {"resume.plan": dump_plan(m.bundle), "resume.waypoints": dump_waypoints(m.bundle)}
    uploaded: list[Any] = []
    if online is not None and not refused:
        uploaded = _upload(args, m.bundle, *online)
        report["uploaded"] = {r.mission_type: r.items for r in uploaded}
        report["verified"] = all(r.verified for r in uploaded)
    if args.out:
        from .plan_cmds import _write_out

        files["resume.json"] = json.dumps(report, indent=1) + "\n"
        _write_out(args.out, files)
    if args.json:
        print(json.dumps(report))
    else:
        _print(args, report, files, uploaded)
    if refused:
        for f in m.findings:
            print(f"  {f}", file=sys.stderr)
        raise ValidationFailed(
            f"{spec.source}: the resumed mission fails validation ({len(m.findings)} finding(s), first: "
            f"{m.findings[0]}); not written or uploaded (--force to anyway)",
            tuple(str(f) for f in m.findings),
        )
    return EXIT_OK


def _print(args: argparse.Namespace, r: dict[str, Any], files: dict[str, str], uploaded: list[Any]) -> None:
    which = f"sortie {r['sortie']}" if r["sortie"] is not None else "the mission"
    if r["stop_from"] == "track":
        t = r["track_stop"]
        at = "at its switch-off" if t["at_switch_off"] else f"{t['off_route_m']:.2f} m off the route"
        where = f"where its track's spray stopped ({t['x_m']:.1f}, {t['y_m']:.1f} m; {at})"
    else:
        extra = " (the vehicle's position, on the leg after it)" if r["stop_from"] == "position" else ""
        where = f"at item {r['from_item']}{extra}"
    print(
        f"{r['file']}: {which} stopped {where}, "
        f"after {r['flown_m']:.1f} m flown and {r['sprayed_before_m']:.1f} m sprayed"
    )
    if r["unsure_m"] > 0.01:
        print(
            f"  warning          the spray may have gone on up to {r['unsure_m']:.1f} m past item {r['from_item']}: "
            "that is sprayed again (--track FILE.csv says where it stopped)"
        )
    entry = (
        f"joining the route {r['run_in_m']:.1f} m before, on the pass (run-in, spray off)"
        if r["run_in_m"] > 1e-6
        else "at a pass start"
    )
    print(f"  restarts         at {r['resumes_at_work_m']:.1f} m of the work, {entry}")
    litres = "" if r["litres"] is None else f" ({r['litres']:.1f} L on {r['sprayed_ha']:.2f} ha)"
    print(
        f"  resumed mission  {r['mission_items']} items, sprays {r['sprayed_m']:.1f} m{litres}, "
        f"flight time {r['flight_time_h_min']} h:min, transit {r['transit_m']:.0f} m"
    )
    if r["over_limits"]:
        print(f"  warning          over the sortie's {', '.join(r['over_limits'])} (the transit to the breakpoint)")
    print(f"  valid            {'ok' if r['valid'] else 'NO: ' + r['validation'][0]}")
    for u in uploaded:
        print(f"  uploaded         {u.mission_type} {u.items} items, verified")
    if args.out:
        print(f"  wrote            {args.out}/ ({', '.join(files)})")
