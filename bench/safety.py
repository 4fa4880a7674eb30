"""Safety corpus at scale: thousands of seeded random fields through the whole job.

Prints a table (planned / refused / violations / worst clearance, by field kind and layout) and
writes JSON. Usage: python bench/safety.py [--count 2000] [--start 0] [--jobs 2] [--headland N] [--json FILE]
[--polygons] (the corpus of polygon obstacles and holes: buildings, ditches, hedges, ponds)
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict

from gcs_planner.safety_check import Outcome, check_field, check_polygon_field


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--count", type=int, default=2000)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--headland", type=int, default=0, help="[field] headland_passes for every field")
    ap.add_argument("--json", default="bench/safety.json")
    ap.add_argument("--polygons", action="store_true", help="fields with polygon obstacles and holes")
    args = ap.parse_args()
    t0 = time.perf_counter()
    seeds = range(args.start, args.start + args.count)
    with ProcessPoolExecutor(args.jobs) as pool:
        check = functools.partial(check_polygon_field if args.polygons else check_field, headland_passes=args.headland)
        outcomes: list[Outcome] = list(pool.map(check, seeds, chunksize=8))
    wall = time.perf_counter() - t0
    rows = []
    for key in sorted({(o.kind, o.layout) for o in outcomes}):
        group = [o for o in outcomes if (o.kind, o.layout) == key]
        c = Counter(o.status for o in group)
        planned = [o for o in group if o.status != "refused"]
        rows.append(
            {
                "kind": key[0],
                "layout": key[1],
                "fields": len(group),
                "planned": c["planned"],
                "refused": c["refused"],
                "violations": c["violation"],
                "worst_route_clearance_m": min((o.route_clearance_m for o in planned), default=math.inf),
                "worst_leg_clearance_m": min((o.leg_clearance_m for o in planned), default=math.inf),
            }
        )
    head = (
        f"{'kind':10} {'layout':9} {'fields':>6} {'planned':>7} {'refused':>7} {'violations':>10} "
        f"{'route m':>8} {'legs m':>8}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['kind']:10} {r['layout']:9} {r['fields']:6d} {r['planned']:7d} {r['refused']:7d} "
            f"{r['violations']:10d} {r['worst_route_clearance_m']:8.3f} {r['worst_leg_clearance_m']:8.3f}"
        )
    total = Counter(o.status for o in outcomes)
    print(
        f"\n{len(outcomes)} fields in {wall:.0f} s: {total['planned']} planned, {total['refused']} refused, "
        f"{total['violation']} violations"
    )
    reasons = Counter(o.detail.split(": ", 2)[-1].split(":")[0][:70] for o in outcomes if o.status == "refused")
    for why, n in reasons.most_common(6):
        print(f"  refused {n:5d}  {why}")
    for o in outcomes:
        if o.status == "violation":
            print(f"  VIOLATION seed {o.seed} ({o.kind}, {o.layout}): {o.detail[:200]}")
    with open(args.json, "w") as fh:
        json.dump({"wall_s": wall, "rows": rows, "outcomes": [asdict(o) for o in outcomes]}, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
