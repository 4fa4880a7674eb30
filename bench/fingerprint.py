"""Fingerprints of every bundled mission's plan, to show a speed-up changed no figure.

Run: python bench/fingerprint.py --save before.json   (on the old code)
     python bench/fingerprint.py --check before.json  (on the new code)

For each mission file under ``missions/`` and the bench's bare and tree squares (``--squares``):
the route (each piece's kind, pass and end points to 1 µm), the coverage figures (target, skip,
overlap, outside, per pass), the sortie split when the file asks for one, and the MAVLink
mission and fence items exactly as uploaded. ``--check`` prints what differs, by how much, and
exits 1 when anything does beyond ``--tol-m2`` on areas (items and route must match exactly).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from pipeline import split_text, square  # noqa: E402

from gcs_planner.pipeline import Stages  # noqa: E402
from gcs_planner.spec import parse_mission  # noqa: E402

SQUARES = {"sq20ha": (447.2, 0), "km": (1000.0, 0), "km250": (1000.0, 250), "km1000": (1000.0, 1000)}


def _digest(rows: list[Any]) -> str:
    return hashlib.sha256(json.dumps(rows).encode()).hexdigest()[:16]


def _route_rows(route: Any) -> list[Any]:
    rows = []
    for r in route.segments:
        s = r.segment
        rows.append(
            [r.kind, r.pass_index, bool(r.spraying), bool(r.pump_on), *(round(v, 6) for v in (*s.start, *s.end))]
        )
    return rows


def _items(items: Any) -> list[Any]:
    return [[i.seq, i.frame, i.command, i.param1, i.param2, i.param3, i.param4, i.x, i.y, round(i.z, 4)] for i in items]


def fingerprint(data: dict[str, Any], name: str) -> dict[str, Any]:
    """The figures of one mission's plan (``data``: the parsed TOML)."""
    spec = parse_mission(data, name, ROOT / "missions")
    stages = Stages(spec)
    planned = stages.plan()
    cov = planned.coverage
    out: dict[str, Any] = {
        "route": _digest(_route_rows(planned.route)),
        "length_m": round(planned.route.total_length_m, 6),
        "areas": {
            "target": cov.target_m2,
            "skip": cov.skip_area_m2,
            "overlap": cov.overlap_area_m2,
            "outside": cov.outside_area_m2,
            "passes": sum(p.sprayed_m2 + p.overlap_m2 + p.outside_m2 + p.skip_m2 for p in cov.passes),
        },
        "coverage_pct": cov.coverage_pct,
    }
    if planned.bundle is not None:
        out["items"] = _digest(_items(planned.bundle.mission))
        out["n_items"] = len(planned.bundle.mission)
        out["fence"] = _digest(_items(planned.bundle.fence))
    job = stages.sorties(planned.route)
    if job is not None:
        out["sorties"] = _digest([_route_rows(s.route) for s in job.sorties])
        out["n_sorties"] = len(job.sorties)
        built = [m.bundle for m in stages.sortie_missions(job) if m.bundle is not None]
        out["sortie_items"] = _digest([_items(b.mission) + _items(b.fence) for b in built])
    return out


def cases(squares: bool) -> dict[str, dict[str, Any]]:
    out = {
        str(p.relative_to(ROOT / "missions")): tomllib.loads(p.read_text(encoding="utf-8"))
        for p in sorted((ROOT / "missions").rglob("*.toml"))
    }
    out["twenty_ha split"] = tomllib.loads(split_text())  # bench/pipeline.py's split case
    # the split job of tests/cli/test_resume_cli.py: 1 L, 2 minutes, transits round the pond
    pond = tomllib.loads((ROOT / "missions" / "pond.toml").read_text(encoding="utf-8"))
    pond["vehicle"].update(tank_l=1.0, flight_time_min=2.0)
    pond["spray"] = {**pond.get("spray", {}), "rate_l_ha": 10.0}
    out["pond split"] = pond
    if squares:
        out.update({k: square(size, trees) for k, (size, trees) in SQUARES.items()})
    return out


def _compare(old: dict[str, Any], new: dict[str, Any], tol_m2: float) -> list[str]:
    diffs = []
    for name in sorted(set(old) | set(new)):
        a, b = old.get(name), new.get(name)
        if a is None or b is None:
            diffs.append(f"{name}: only in {'new' if a is None else 'old'}")
            continue
        for key in sorted(set(a) | set(b)):
            va, vb = a.get(key), b.get(key)
            if key == "areas":
                for k in va:
                    if abs(va[k] - vb[k]) > tol_m2:
                        diffs.append(f"{name}: area {k} {va[k]:.6f} -> {vb[k]:.6f} ({vb[k] - va[k]:+.6f} m²)")
            elif key == "coverage_pct":
                if abs(va - vb) > 1e-6:
                    diffs.append(f"{name}: coverage {va:.6f} -> {vb:.6f} %")
            elif va != vb:
                diffs.append(f"{name}: {key} {va} -> {vb}")
    return diffs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--save", type=Path, help="write the fingerprints to this JSON file")
    ap.add_argument("--check", type=Path, help="compare with fingerprints saved before; exit 1 on a difference")
    ap.add_argument("--squares", action="store_true", help="also the bench squares (km1000 takes ~10 s)")
    ap.add_argument("--only", help="comma-separated case names")
    ap.add_argument("--tol-m2", type=float, default=1e-6, help="area tolerance for --check (m²)")
    args = ap.parse_args()
    todo = cases(args.squares)
    if args.only:
        todo = {k: v for k, v in todo.items() if k in args.only.split(",")}
    prints = {}
    for name, data in todo.items():
        prints[name] = fingerprint(data, name)
        f = prints[name]
        cells = f"route {f['route']} cov {f['coverage_pct']:9.5f} % items {f.get('n_items', '-')!s:>6}"
        print(f"{name:28} {cells} sorties {f.get('n_sorties', '-')}")
    if args.save:
        args.save.write_text(json.dumps(prints, indent=1) + "\n")
    if args.check:
        old = json.loads(args.check.read_text())
        old = {k: v for k, v in old.items() if k in prints}
        diffs = _compare(old, prints, args.tol_m2)
        print("\n".join(diffs) if diffs else "no figure changed")
        return 1 if diffs else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
