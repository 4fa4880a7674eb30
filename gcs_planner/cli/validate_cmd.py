"""``gcs-plan validate``: the dry run for CI. A .plan or .waypoints file alone is checked
without loading the planner; a mission file is planned, and ``--mission`` reads one for its
zones, area and limits."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError
from ..mission.validate import validate_bundle
from ..mission_source import load_bundle, planned_job

if TYPE_CHECKING:
    from ..spec import MissionSpec

__all__ = ["cmd_validate"]


def _validate_sorties(args: argparse.Namespace, spec: MissionSpec) -> int:
    """A split job: the whole job (its length over the item capacity is what the sorties are for)
    and every sortie, each against the file's checks."""
    from ..pipeline import Stages, checks_for
    from ..spec import load_mission

    stages = Stages(spec)
    planned = stages.plan(coverage=False)
    job = stages.sorties(planned.route)
    if planned.bundle is None or job is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to build the mission items)")
    checks = checks_for(load_mission(args.mission)) if args.mission else checks_for(spec)
    whole = [
        f
        for f in validate_bundle(planned.bundle, checks)
        if not (f.check == "capacity" and f.mission_type == "mission")
    ]
    missions = stages.sortie_missions(job)
    rows = [
        (m.name, len(m.bundle.mission) if m.bundle else 0, [str(f) for f in m.findings] if m.bundle else ["no bundle"])
        for m in missions
    ]
    valid = not whole and all(not r[2] for r in rows)
    if args.json:
        body = {
            "file": args.file,
            "valid": valid,
            "whole_job": {"items": len(planned.bundle.mission), "findings": [asdict(f) for f in whole]},
            "sorties": [{"sortie": n, "mission_items": k, "valid": not f, "findings": f} for n, k, f in rows],
        }
        print(json.dumps(body))
        return 0 if valid else 1
    status = "valid" if not whole else f"{len(whole)} finding(s)"
    print(
        f"{args.file}: whole job {status} ({len(planned.bundle.mission)} mission items, flown as {len(rows)} sorties)"
    )
    for f in whole:
        print(f"  {f}")
    for name, k, found in rows:
        print(f"  {name}  {'valid' if not found else f'{len(found)} finding(s)'} ({k} mission items)")
        for line in found:
            print(f"    {line}")
    return 0 if valid else 1


def cmd_validate(args: argparse.Namespace) -> int:
    if Path(args.file).suffix.lower() == ".toml":  # read once, planned (whole or in sorties)
        from ..spec import load_mission

        spec = load_mission(args.file)
        if spec.split_into_sorties:
            return _validate_sorties(args, spec)
        bundle, checks, *_ = planned_job(spec)
    else:
        bundle, checks, _ = load_bundle(args.file, args.autopilot)
    if args.mission:  # checks from that mission file's zones, area and limits
        from ..pipeline import checks_for
        from ..spec import load_mission

        checks = checks_for(load_mission(args.mission))
    findings = validate_bundle(bundle, checks)
    counts = {"mission": len(bundle.mission), "fence": len(bundle.fence), "rally": len(bundle.rally)}
    if args.json:
        print(
            json.dumps(
                {
                    "file": args.file,
                    "profile": bundle.profile.name,
                    "items": counts,
                    "valid": not findings,
                    "findings": [asdict(f) for f in findings],
                    "skipped": list(checks.skipped),
                }
            )
        )
    else:
        status = "valid" if not findings else f"{len(findings)} finding(s)"
        print(
            f"{args.file}: {status} ({bundle.profile.name}; {counts['mission']} mission, {counts['fence']} fence, "
            f"{counts['rally']} rally items)"
        )
        for f in findings:
            print(f"  {f}")
        for s in checks.skipped:
            print(f"  not checked: {s}")
    return 0 if not findings else 1
