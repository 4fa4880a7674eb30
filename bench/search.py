"""Benchmark: the exact solver and the paper's GA on seeded random fields up to 1 km x 1 km.

Run: python bench/search.py [--runs N] [--sizes 100:25,1000:1000] [--json FILE]

Per size it plans `runs` seeded scenarios (r_p 1.5-4 m, r_z 1-5 m, obstacles of radius 0.5-6 m,
10 % of them placed next to another so that detours interact) and prints:
- the obstacle-free plan of the same field (the baseline, measured in the same run),
- building the detour candidates (shared by both searches), the exact search, the GA search,
  the whole exact plan, and its ratio to the baseline,
- the GA's optimality gap, GA objective / exact objective - 1.
Scenarios with a wall of zones that no detour can pass are redrawn (and counted).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs_planner.core.planner import plan, side_choices  # noqa: E402
from gcs_planner.core.scenarios import random_problem  # noqa: E402
from gcs_planner.core.search import ExactSearch, GeneticSearch  # noqa: E402
from gcs_planner.errors import PlanningError  # noqa: E402


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def run_size(size_m: float, obstacles: int, runs: int, seed0: int) -> dict:
    rows = []
    redrawn = 0
    seed = seed0
    while len(rows) < runs and redrawn < 20 * runs:
        rng = np.random.default_rng(seed)
        seed += 1
        rp, rz = float(rng.uniform(1.5, 4.0)), float(rng.uniform(1.0, 5.0))
        problem = random_problem(
            rng,
            width_m=size_m,
            length_m=size_m,
            obstacles=obstacles,
            radius_m=(0.5, 6.0),
            spray_radius_m=rp,
            turn_radius_m=rz,
            clustered=0.1,
        )
        try:
            (clusters, evaluate), t_build = _timed(side_choices, problem)
        except PlanningError:
            redrawn += 1
            continue
        _, t_base = _timed(plan, replace(problem, zones=()))
        exact, t_exact = _timed(ExactSearch(), clusters, evaluate)
        ga, t_ga = _timed(GeneticSearch(seed=seed), clusters, evaluate)
        full, t_plan = _timed(plan, problem)
        rows.append(
            {
                "seed": seed - 1,
                "r_p": rp,
                "r_z": rz,
                "passes": len(full.passes),
                "avoided": len(full.avoided),
                "clusters": len(clusters),
                "largest_cluster": max((c.size for c in clusters), default=0),
                "baseline_s": t_base,
                "candidates_s": t_build,
                "exact_search_s": t_exact,
                "ga_search_s": t_ga,
                "exact_plan_s": t_plan,
                "exact_plan_vs_baseline": t_plan / t_base,
                "ga_vs_exact_search": t_ga / t_exact if t_exact > 0 else None,
                "ga_gap": ga.objective / exact.objective - 1.0,
                "exact_evaluations": exact.evaluations,
                "ga_evaluations": ga.evaluations,
            }
        )
    med = lambda k: statistics.median(r[k] for r in rows) if rows else None  # noqa: E731
    return {
        "field_m": size_m,
        "obstacles": obstacles,
        "runs": len(rows),
        "redrawn": redrawn,
        "median": {
            k: med(k)
            for k in (
                "baseline_s",
                "candidates_s",
                "exact_search_s",
                "ga_search_s",
                "exact_plan_s",
                "exact_plan_vs_baseline",
                "ga_vs_exact_search",
            )
        },
        "max_ga_gap": max((r["ga_gap"] for r in rows), default=None),
        "ga_optimal_runs": sum(r["ga_gap"] <= 1e-12 for r in rows),
        "rows": rows,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="100:25,300:150,1000:1000,1000:2000", help="FIELD_M:OBSTACLES,...")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    args = ap.parse_args()
    results = []
    header = (
        f"{'field':>7} {'obst':>5} {'runs':>4} {'redrawn':>7} {'baseline':>9} {'candid.':>8} "
        f"{'exact':>8} {'GA':>8} {'plan':>8} {'plan/base':>9} {'GA/exact':>9} {'GA gap':>9} {'GA opt':>6}"
    )
    print(header)
    print("-" * len(header))
    for spec in args.sizes.split(","):
        size, count = spec.split(":")
        r = run_size(float(size), int(count), args.runs, args.seed)
        results.append(r)
        m = r["median"]
        if not r["runs"]:
            print(f"{r['field_m']:>6.0f}m {r['obstacles']:>5} {0:>4} {r['redrawn']:>7}  (no feasible scenario)")
            continue
        print(
            f"{r['field_m']:>6.0f}m {r['obstacles']:>5} {r['runs']:>4} {r['redrawn']:>7} {m['baseline_s']:>8.3f}s "
            f"{m['candidates_s']:>7.3f}s {m['exact_search_s']:>7.4f}s {m['ga_search_s']:>7.3f}s "
            f"{m['exact_plan_s']:>7.3f}s {m['exact_plan_vs_baseline']:>8.1f}x {m['ga_vs_exact_search']:>8.0f}x "
            f"{r['max_ga_gap']:>9.2e} {r['ga_optimal_runs']:>3}/{r['runs']}"
        )
    print("(medians over the runs; GA gap: the largest GA objective / exact objective - 1)")
    text = json.dumps({"benchmark": "search", "sizes": results}, indent=1)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
