"""Benchmark: fence circle merging where the route keeps away from many zones.

Run: python bench/fence_merge.py [--zones 500,1000,2000] [--budget 300] [--json FILE] [--base DIR]

Zones (radius 1-3.5 m, seeded) scattered over a 1 km square whose western half the route sweeps
in passes 4 m apart, sampled every 2 m (250 passes, about 125,000 vertices): the eastern half's
zones merge with each other, many pairs of them clear of the route. Each count runs in its own
process and times ``merge_circles`` down to ``--budget`` circles; ``circles`` and ``sum r`` show
what came out (they match ``before`` when the merge is unchanged). ``--base DIR``: a checkout of
the code before, run in the same session: the ``before`` columns (2,000 zones took 434 s at
7f87e19 on a machine about three times slower than the eighth round's).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def half_swept_route(size_m: float = 1000.0, spacing_m: float = 4.0, step_m: float = 2.0) -> np.ndarray:
    """A route sweeping x in [0, size / 2] by passes ``spacing_m`` apart, a vertex every ``step_m``."""
    corners = []
    for k, x in enumerate(np.arange(0.0, size_m / 2 + 1e-9, spacing_m)):
        ends = [(x, 0.0), (x, size_m)]
        corners += ends if k % 2 == 0 else ends[::-1]
    c = np.array(corners)
    pieces = []
    for p, q in zip(c[:-1], c[1:]):
        n = max(1, int(np.hypot(*(q - p)) / step_m))
        pieces.append(p + (q - p) * np.linspace(0.0, 1.0, n, endpoint=False)[:, None])
    return np.vstack([*pieces, c[-1:]])


def one(root: Path, zones: int, budget: int) -> dict[str, Any]:
    """Time one merge with the code at ``root`` (this process imports it)."""
    sys.path.insert(0, str(root))
    from gcs_planner.mission.fence_circles import FenceCircle, merge_circles

    rng = np.random.default_rng(zones)
    xy, r = rng.uniform(0.0, 1000.0, (zones, 2)), rng.uniform(1.0, 3.5, zones)
    circles = [FenceCircle((float(x), float(y)), float(rr), (f"Z{k}",)) for k, ((x, y), rr) in enumerate(zip(xy, r))]
    route = half_swept_route()
    t = time.perf_counter()
    got = merge_circles(circles, route, budget)
    return {"s": time.perf_counter() - t, "circles": len(got), "sum_r": sum(c.radius_m for c in got)}


def _in_process(root: Path, zones: int, budget: int) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": str(root)}
    argv = [sys.executable, __file__, "--one", str(root), str(zones), str(budget)]
    out = subprocess.run(argv, env=env, capture_output=True, text=True, check=True).stdout
    result: dict[str, Any] = json.loads(out)
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--zones", default="500,1000,2000", help="comma-separated zone counts")
    ap.add_argument("--budget", type=int, default=300, help="circles allowed (merging stops there)")
    ap.add_argument("--json", type=Path, help="also write the results to this file")
    ap.add_argument("--base", type=Path, help="a checkout of the code before: the before columns")
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(Path(args.one[0]), int(args.one[1]), int(args.one[2]))))
        return 0
    rows = []
    print(f"{'zones':>6} {'s':>9} {'circles':>8} {'sum r':>14} {'before':>9} {'bef circ':>8} {'ratio':>7}")
    for n in [int(z) for z in args.zones.split(",")]:
        row: dict[str, Any] = {"zones": n, **_in_process(ROOT, n, args.budget)}
        if args.base:
            row["before"] = _in_process(args.base.resolve(), n, args.budget)
        rows.append(row)
        b = row.get("before")
        tail = f" {b['s']:9.3f} {b['circles']:8d} {row['s'] / b['s']:7.3f}" if b else ""
        print(f"{n:6d} {row['s']:9.3f} {row['circles']:8d} {row['sum_r']:14.6f}{tail}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
