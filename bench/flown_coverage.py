"""Bench: a 20 ha job split into sorties, flown in the simulator; flown against planned coverage.

Run: python bench/flown_coverage.py [--mission missions/twenty_ha.toml] [--speedup 200] [--json FILE]
                                    [--skip-fly]

The mission file is taken with ``[spray] rate_l_ha = 10``, ``[vehicle] tank_l = 20``,
``flight_time_min = 12`` and no ``mission_capacity`` (the autopilot's 650 items). It prints:

1. the plan: each sortie's items, litres and minutes against 650 / 20 L / 12 min;
2. ``gcs-plan fly --port sim`` as a user runs it (tank and battery simulated, a failsafe RTL when
   either runs out): which sorties reached their last item, the flown coverage (every flight's
   boom swath, union) against the plan's, litres per hectare;
3. the same sorties flown offline in the flight model without a battery limit (simulated time, no
   sockets): each sortie's flown minutes against its planned minutes, and the coverage the flights
   give when every sortie is flown to its end; and at each breakpoint inside a pass the pass's strip
   (10 m either way) left unsprayed and sprayed by both sorties, flown and planned (the plan's exact
   footprints from the coverage module).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs_planner.core.bands import union_of  # noqa: E402
from gcs_planner.geo import LocalFrame  # noqa: E402
from gcs_planner.mavlink.sim.flight import FlightModel, fly_mission  # noqa: E402
from gcs_planner.pipeline import Stages  # noqa: E402
from gcs_planner.spec import load_mission  # noqa: E402
from gcs_planner.track import (  # noqa: E402
    boom_swath,
    flown_cover,
    job_seams,
    planned_swaths,
    read_track,
    seam_cover,
    sortie_runs,
)

TANK_L, RATE_L_HA, FLIGHT_MIN, CAPACITY = 20.0, 10.0, 12.0, 650


def job_file(source: Path, folder: Path) -> Path:
    """``source`` as a real job: 10 L/ha, a 20 L tank, 12 minutes, the autopilot's own item limit."""
    lines = [ln for ln in source.read_text().splitlines() if not ln.strip().startswith("mission_capacity")]
    text = "\n".join(lines) + "\n"
    text = text.replace("[vehicle]\n", f"[vehicle]\ntank_l = {TANK_L:g}\nflight_time_min = {FLIGHT_MIN:g}\n", 1)
    text += f"\n[spray]\nrate_l_ha = {RATE_L_HA:g}\n"
    out = folder / source.name
    out.write_text(text)
    return out


def fly_offline(spec, bundle):
    """One sortie in the flight model, unlimited battery and tank: (flown s, xy, spraying, litres)."""
    limits, v = spec.vehicle.limits(), spec.vehicle
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    fm = FlightModel(
        frame,
        limits.speed_m_s,
        limits.max_lateral_accel_m_s2,
        pump_latency_s=v.pump_latency_s,
        spray_on_pwm=v.spray.on_pwm,
        litres_per_m=spec.application().litres(1.0),
    )
    fly_mission(fm, list(bundle.mission), 1, dt_s=0.05)
    xy = spec.frame().to_local(frame.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track])))
    return fm.t, xy, np.array([p.spraying for p in fm.track]), fm.sprayed_l


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mission", default=str(ROOT / "missions" / "twenty_ha.toml"))
    ap.add_argument("--speedup", type=float, default=200.0, help="simulated seconds per wall second for fly")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    ap.add_argument("--skip-fly", action="store_true", help="only the offline flights (no gcs-plan fly)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    tmp = Path(tempfile.mkdtemp(prefix="flown-"))
    path = job_file(Path(args.mission), tmp)
    spec = load_mission(path)
    stages = Stages(spec)
    planned = stages.plan()
    job = stages.sorties(planned.route)
    missions = stages.sortie_missions(job)
    app = spec.application()
    out: dict = {"mission": args.mission, "job_file": str(path), "planned_coverage_pct": planned.coverage.coverage_pct}

    print(f"{args.mission} at {RATE_L_HA:g} L/ha, tank {TANK_L:g} L, {FLIGHT_MIN:g} min, {CAPACITY} items")
    n = len(job.sorties)
    print(f"planned coverage {planned.coverage.coverage_pct:.2f} %, {n} sorties (bound {job.lower_bound})")
    rows = []
    for m in missions:
        s = m.sortie
        litres = app.litres(s.sprayed_m)
        rows.append(
            {"sortie": s.number, "items": len(m.bundle.mission), "litres": litres, "planned_min": s.flight_time_s / 60}
        )
    limits_ok = all(
        r["items"] <= CAPACITY and r["litres"] <= TANK_L + 1e-9 and r["planned_min"] <= FLIGHT_MIN for r in rows
    )
    out["limits_ok"] = limits_ok

    if not args.skip_fly:
        track = tmp / "track.csv"
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "gcs_planner", "fly", str(path), "--port", "sim", "--json"]
        cmd += ["--speedup", f"{args.speedup:g}", "--track", str(track)]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            return 1
        summary = json.loads(r.stdout)
        flown = read_track(str(track))
        cover = flown_cover(flown, spec)
        out["fly"] = {
            "wall_s": wall,
            "complete": summary["complete"],
            "ended_early": summary["ended_early"],
            "coverage_pct": cover.coverage_pct,
            "sprayed_l": summary.get("sprayed_l"),
            "flown_l_ha": summary.get("flown_l_ha"),
            "rtl_over_zones": summary.get("rtl_over_zones"),
        }
        print(
            f"\ngcs-plan fly --port sim --speedup {args.speedup:g}: {wall:.0f} s wall, "
            f"{len(summary['flown'])} sorties flown, {len(summary['ended_early'])} ended early by a failsafe RTL"
        )
        for e in summary["ended_early"]:
            print(f"  {e['mission']} at item {e['last_item']}: {e['reason']}")
        print(
            f"  flown coverage {cover.coverage_pct:.2f} % (plan {planned.coverage.coverage_pct:.2f} %), "
            f"{summary.get('sprayed_l', 0):.1f} L, {summary.get('flown_l_ha') or 0:.2f} L/ha over the covered target"
        )
        runs = sortie_runs(flown)
        for k, run in enumerate(runs[: len(rows)]):
            rows[k]["fly_min"] = float(flown.t_s[run][-1] - flown.t_s[run][0]) / 60.0

    swaths, r_p = [], stages.problem.spray_radius_m
    for k, m in enumerate(missions):
        t, xy, spraying, litres = fly_offline(spec, m.bundle)
        rows[k]["offline_min"] = t / 60.0
        rows[k]["offline_l"] = litres
        swaths.append(shapely.intersection(boom_swath(xy, spraying, r_p), stages.target))
    union = union_of(swaths)
    offline_pct = 100.0 * union.area / stages.target.area
    twice = sum(s.area for s in swaths) - union.area
    seams = job_seams(job)
    flown_seams = seam_cover(swaths, seams, stages.target, r_p)
    plan_seams = seam_cover(planned_swaths(job, r_p), seams, stages.target, r_p)
    out["offline"] = {
        "coverage_pct": offline_pct,
        "twice_between_sorties_m2": twice,
        "seams_flown": [s.to_json() for s in flown_seams],
        "seams_planned": [s.to_json() for s in plan_seams],
    }
    out["sorties"] = rows

    print("\nsortie  items  litres  planned min  fly min  offline min  offline L")
    for r in rows:
        fly_min = f"{r['fly_min']:7.1f}" if "fly_min" in r else "      -"
        print(
            f"{r['sortie']:6d}  {r['items']:5d}  {r['litres']:6.2f}  {r['planned_min']:11.1f}  {fly_min}"
            f"  {r['offline_min']:11.1f}  {r['offline_l']:9.2f}"
        )
    verdict = "ok" if limits_ok else "NOT MET"
    print(f"limits (<= {CAPACITY} items, <= {TANK_L:g} L, <= {FLIGHT_MIN:g} min planned): {verdict}")
    print(
        f"\noffline, every sortie to its end: coverage {offline_pct:.2f} % "
        f"(plan {planned.coverage.coverage_pct:.2f} %, {offline_pct - planned.coverage.coverage_pct:+.2f} points); "
        f"sprayed by two sorties {twice:.2f} m^2"
    )
    print("seam (breakpoint inside a pass)   flown skipped / twice m^2   planned skipped / twice m^2")
    for f, p in zip(flown_seams, plan_seams):
        print(
            f"  sortie {f.flight + 1:2d} -> {f.flight + 2:2d} at ({f.x_m:6.1f}, {f.y_m:6.1f})"
            f"      {f.skipped_m2:6.3f} / {f.twice_m2:6.3f}            {p.skipped_m2:6.3f} / {p.twice_m2:6.3f}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: v for k, v in out.items() if k != "sorties"}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
