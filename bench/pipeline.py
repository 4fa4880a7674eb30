"""Benchmark: every stage of `gcs-plan plan` from the paper's field to a 5 km² one.

Run: python bench/pipeline.py [--cases paper,20ha,km,km1000,5km2] [--repeat N] [--json FILE]

Each case runs in its own process (so that its peak memory is its own) and times, once the
mission file is parsed: the route, spray control, coverage, the mission build (items, fence,
rally) and validation, and the whole (route to validation). Beside them the route of the same
field without obstacles, timed in the same process: ``ratio`` is whole / that route. Peak memory
is the process's peak resident set (ru_maxrss: interpreter, numpy, shapely and GEOS included).
Times are wall clock (perf_counter); ``cpu`` is the whole's process CPU time (process_time), the
steadier figure on a machine shared with other work. ``--repeat N`` keeps each time's minimum.
Growth exponents come from the bare squares (20 ha, 1 km², 5 km², same vehicle) and from the
1 km² square with 250 and 1,000 trees: log(t2 / t1) / log(x2 / x1).

Fields2Cover 2.1 (C++; not installed here) plans the bare 1 km² path in 0.257 s on a machine of
this project's kind (issue 12): the column ``f2c`` is whole / 0.257 s for that field.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs_planner.core.spray import apply_spray_control  # noqa: E402
from gcs_planner.mission.validate import validate_bundle  # noqa: E402
from gcs_planner.pipeline import Stages, checks_for, coverage_of  # noqa: E402
from gcs_planner.spec import parse_mission  # noqa: E402

F2C_BARE_KM2_S = 0.257  # Fields2Cover 2.1, bare 1 km² boustrophedon + Dubins U-turns (issue 12)
STAGES = ("route", "spray", "coverage", "mission", "validate")


def square(size_m: float, trees: int = 0, seed: int = 12) -> dict[str, Any]:
    """The issue's square: r_p 2, r_z 2, passes at 90°, ``trees`` of radius 0.5-3 m at least 12 m apart."""
    data: dict[str, Any] = {
        "schema": 1,
        "mission": {"origin": {"lat": 52.2, "lon": 0.12, "alt": 10.0}, "mission_capacity": 100_000},
        "field": {"polygon": [[0, 0], [size_m, 0], [size_m, size_m], [0, size_m]], "pass_angle_deg": 90},
        "vehicle": {
            "spray_radius": 2.0,
            "speed": 5.0,
            "min_turn_radius": 2.0,
            "safety_distance": 0.5,
            "altitude": 3.0,
        },
    }
    rng = np.random.default_rng(seed)
    centres: list[tuple[float, float]] = []
    while len(centres) < trees:
        c = rng.uniform(15.0, size_m - 15.0, 2)
        if not centres or np.min(np.hypot(*(np.asarray(centres) - c).T)) >= 12.0:
            centres.append((float(c[0]), float(c[1])))
    data["obstacles"] = [
        {"name": f"tree{i}", "center": list(c), "radius": round(float(rng.uniform(0.5, 3.0)), 3)}
        for i, c in enumerate(centres)
    ]
    return data


def _mission(name: str) -> dict[str, Any]:
    return tomllib.loads((ROOT / "missions" / name).read_text(encoding="utf-8"))


CASES: dict[str, tuple[str, Any]] = {
    "paper": ("missions/paper_sec4.toml", lambda: _mission("paper_sec4.toml")),
    "20ha": ("missions/twenty_ha.toml", lambda: _mission("twenty_ha.toml")),
    "sq20ha": ("447 m square, bare", lambda: square(447.2)),
    "km": ("1 km square, bare", lambda: square(1000.0)),
    "km250": ("1 km square, 250 trees", lambda: square(1000.0, 250)),
    "km1000": ("1 km square, 1,000 trees", lambda: square(1000.0, 1000)),
    "5km2": ("2.2 km square, bare", lambda: square(2200.0)),
}


def run_case(name: str) -> dict[str, Any]:
    """One case in this process: stage times, the bare route, peak memory."""
    data = CASES[name][1]()
    spec = parse_mission(data, name, ROOT / "missions")
    bare = parse_mission({**data, "obstacles": []}, name, ROOT / "missions")
    t: dict[str, float] = {}
    cpu: dict[str, float] = {}

    def timed(key: str, fn: Any, *args: Any) -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn(*args)
        t[key], cpu[key] = time.perf_counter() - t0, time.process_time() - c0
        return out

    t_all, c_all = time.perf_counter(), time.process_time()
    stages = Stages(spec)
    route = timed("route", stages.route)
    p = stages.problem
    control = spec.spray_control()
    sprayed = timed("spray", apply_spray_control, route, p.field, stages.target, p.spray_radius_m, control)
    cov = timed("coverage", coverage_of, spec, sprayed, stages.target, p)
    built = timed("mission", stages.mission, sprayed)
    findings = timed("validate", validate_bundle, built[0], checks_for(spec)) if built else []
    whole, whole_cpu = time.perf_counter() - t_all, time.process_time() - c_all
    t0 = time.perf_counter()
    Stages(bare).route()
    bare_s = time.perf_counter() - t0
    return {
        "case": name,
        "field": CASES[name][0],
        "area_m2": float(p.field.area),
        "obstacles": len(spec.obstacles),
        "passes": len(route.plan.passes),
        "path_length_m": route.total_length_m,
        "coverage_pct": cov.coverage_pct,
        "mission_items": len(built[0].mission) if built else 0,
        "findings": len(findings),
        "stages_s": t,
        "stages_cpu_s": cpu,
        "whole_s": whole,
        "whole_cpu_s": whole_cpu,
        "bare_route_s": bare_s,
        "ratio": whole / bare_s,
        "f2c": whole / F2C_BARE_KM2_S if name == "km" else None,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def _fastest(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row from repeated runs of a case: each time (stage, whole, bare route) its minimum."""
    row = dict(runs[0])
    for key in ("stages_s", "stages_cpu_s"):
        row[key] = {s: min(r[key][s] for r in runs) for s in runs[0][key]}
    for key in ("whole_s", "whole_cpu_s", "bare_route_s"):
        row[key] = min(r[key] for r in runs)
    row["ratio"] = row["whole_s"] / row["bare_route_s"]
    row["f2c"] = row["whole_s"] / F2C_BARE_KM2_S if row["case"] == "km" else None
    row["runs"] = len(runs)
    return row


def _exponent(rows: dict[str, dict[str, Any]], a: str, b: str, x: str) -> float | None:
    if a not in rows or b not in rows:
        return None
    ya, yb = rows[a]["whole_s"], rows[b]["whole_s"]
    xa, xb = rows[a][x], rows[b][x]
    return math.log(yb / ya) / math.log(xb / xa)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated: " + ", ".join(CASES))
    ap.add_argument("--json", help="also write the results to this file")
    ap.add_argument("--repeat", type=int, default=1, help="run each case N times, keep each time's minimum")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # child process: one case, JSON on stdout
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_case(args.one)))
        return 0
    rows: dict[str, dict[str, Any]] = {}
    head = f"{'case':8} {'ha':>7} {'obst':>5} " + " ".join(f"{s:>8}" for s in STAGES)
    print(head + f" {'whole':>8} {'cpu':>8} {'bare rt':>8} {'ratio':>6} {'MB':>6}")
    for name in args.cases.split(","):
        runs = [
            json.loads(
                subprocess.run(
                    [sys.executable, __file__, "--one", name], capture_output=True, text=True, check=True
                ).stdout
            )
            for _ in range(args.repeat)
        ]
        r = rows[name] = _fastest(runs)
        cells = " ".join(f"{r['stages_s'].get(s, 0.0):8.3f}" for s in STAGES)
        print(
            f"{name:8} {r['area_m2'] / 1e4:7.1f} {r['obstacles']:5d} {cells} {r['whole_s']:8.3f} "
            f"{r['whole_cpu_s']:8.3f} {r['bare_route_s']:8.3f} {r['ratio']:6.2f} {r['peak_rss_mb']:6.0f}"
        )
    growth = {
        "area_20ha_to_1km2": _exponent(rows, "sq20ha", "km", "area_m2"),
        "area_1km2_to_5km2": _exponent(rows, "km", "5km2", "area_m2"),
        "area_20ha_to_5km2": _exponent(rows, "sq20ha", "5km2", "area_m2"),
        "obstacles_250_to_1000": _exponent(rows, "km250", "km1000", "obstacles"),
    }
    print("\ngrowth exponents (whole time):", ", ".join(f"{k} {v:.2f}" for k, v in growth.items() if v is not None))
    if "km" in rows:
        print(f"1 km² bare whole plan / Fields2Cover's bare path ({F2C_BARE_KM2_S} s): {rows['km']['f2c']:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"cases": rows, "growth": growth}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
