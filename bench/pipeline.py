"""Benchmark: every stage of `gcs-plan plan` from the paper's field to a 5 km² one.

Run: python bench/pipeline.py [--cases paper,20ha,km,km1000,5km2,cli] [--repeat N] [--json FILE] [--base DIR]

Each case runs in its own process (so that its peak memory is its own) and times, once the
mission file is parsed and every module imported (pyproj too, which ``plan`` imports on first
use: 0.06-0.08 s that the ``cli`` rows and the CLI's ``planning_time_s`` include): the route,
spray control and coverage (each with its hand-back of the memory it freed, run by
``pipeline.Stages`` as ``plan`` runs them), the mission build (items, fence, rally) and
validation, and the whole
(route to validation). Beside them the route of the same
field without obstacles, timed in the same process: ``ratio`` is whole / that route. Peak memory
is the process's peak resident set (ru_maxrss: interpreter, numpy, shapely and GEOS included).
Times are wall clock (perf_counter); ``cpu`` is the whole's process CPU time (process_time), the
steadier figure on a machine shared with other work. ``--repeat N`` keeps each time's minimum
and the peak memory's maximum.
Growth exponents come from the bare squares (20 ha, 1 km², 5 km², same vehicle) and from the
1 km² square with 250, 1,000 and 2,000 trees: log(t2 / t1) / log(x2 / x1).

``cli`` times commands as a user runs them, process start and imports included:
``gcs-plan plan missions/paper_sec4.toml``; ``plan --json`` of twenty_ha, of the bare 1 km² square
and of the one with 1,000 trees (the squares written to temporary TOML files), with the least and
median ``planning_time_s`` they report (issue 12's own measure, pyproj's import inside it);
``gcs-plan compare missions/twenty_ha.toml``, and on
the ``split`` job (twenty_ha in sorties, written to a temporary TOML file) ``export --sortie 2``
and ``resume --sortie 2 --from-item 40`` (wall and the child's CPU; one warm-up run first,
bytecode written as an installed package has it). ``sorties`` is the split of a job into sorties
and each sortie's mission built and validated (the ``split`` case only).

``--base DIR``: a checkout of the code before (e.g. ``git worktree`` or ``git archive`` of main),
each case run with it alternately in the same session: the ``before`` columns.

Fields2Cover 2.1 (C++; not installed here) plans the bare 1 km² path in 0.257 s on a machine of
this project's kind (issue 12): the column ``f2c`` is whole / 0.257 s for that field.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pyproj  # noqa: F401  (the mission build's lazy import: loaded before the clock, as gcs_planner is)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gcs_planner.mission.validate import validate_bundle  # noqa: E402
from gcs_planner.pipeline import Stages, checks_for  # noqa: E402
from gcs_planner.spec import parse_mission  # noqa: E402

F2C_BARE_KM2_S = 0.257  # Fields2Cover 2.1, bare 1 km² boustrophedon + Dubins U-turns (issue 12)
STAGES = ("route", "spray", "coverage", "mission", "validate", "sorties")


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


def square_text(size_m: float, trees: int = 0) -> str:
    """``square`` as a mission file, for the command rows (written here: Python reads TOML but
    does not write it; ``main`` checks it reads back as ``square``)."""
    d = square(size_m, trees)
    o, m, f = d["mission"]["origin"], d["mission"], d["field"]
    lines = [
        "schema = 1",
        *([] if d["obstacles"] else ["obstacles = []"]),
        "",
        "[mission]",
        f"origin = {{ lat = {o['lat']!r}, lon = {o['lon']!r}, alt = {o['alt']!r} }}",
        f"mission_capacity = {m['mission_capacity']}",
        "",
        "[field]",
        f"polygon = {json.dumps(f['polygon'])}",
        f"pass_angle_deg = {f['pass_angle_deg']}",
        "",
        "[vehicle]",
        *(f"{k} = {v!r}" for k, v in d["vehicle"].items()),
    ]
    for ob in d["obstacles"]:
        lines += ["", "[[obstacles]]", f"name = {json.dumps(ob['name'])}", f"center = {json.dumps(ob['center'])}"]
        lines.append(f"radius = {ob['radius']!r}")
    return "\n".join(lines) + "\n"


def _mission(name: str) -> dict[str, Any]:
    return tomllib.loads((ROOT / "missions" / name).read_text(encoding="utf-8"))


def split_text() -> str:
    """twenty_ha.toml as a job of sorties (README, Sorties): 10 L/ha, a 20 L tank, 12 minutes, and
    ArduPilot's default 650 mission items (the file's SD-card capacity dropped)."""
    text = (ROOT / "missions" / "twenty_ha.toml").read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("mission_capacity")]
    assert "[vehicle]" in lines and "[spray]" not in lines, "the split case adds to [vehicle] and [spray]"
    at = lines.index("[vehicle]") + 1
    added = [*lines[:at], "tank_l = 20", "flight_time_min = 12", *lines[at:], "", "[spray]", "rate_l_ha = 10", ""]
    return "\n".join(added)


CASES: dict[str, tuple[str, Any]] = {
    "paper": ("missions/paper_sec4.toml", lambda: _mission("paper_sec4.toml")),
    "20ha": ("missions/twenty_ha.toml", lambda: _mission("twenty_ha.toml")),
    "split": ("twenty_ha.toml, 20 L tank, 12 min", lambda: tomllib.loads(split_text())),
    "sq20ha": ("447 m square, bare", lambda: square(447.2)),
    "km": ("1 km square, bare", lambda: square(1000.0)),
    "km250": ("1 km square, 250 trees", lambda: square(1000.0, 250)),
    "km1000": ("1 km square, 1,000 trees", lambda: square(1000.0, 1000)),
    "km2000": ("1 km square, 2,000 trees", lambda: square(1000.0, 2000)),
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
    _ = stages.target  # the field less the zones: in the whole, not in spray control's column
    # the stages as ``plan`` runs them: spray control keeps its arc swaths for the coverage, each
    # hands back the memory it freed
    sprayed = timed("spray", functools.partial(stages.switched, coverage_next=True), route)
    cov = timed("coverage", stages.coverage, sprayed)
    built = timed("mission", stages.mission, sprayed)
    findings = timed("validate", validate_bundle, built[0], checks_for(spec)) if built else []
    if spec.split_into_sorties:  # the split, and each sortie built and validated
        timed("sorties", lambda: stages.sortie_missions(stages.sorties(sprayed)))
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


COMMANDS = {  # "{split}", "{km}", "{km1000}": split_text(), square_text() written to temporary files
    "plan paper_sec4": ["plan", "missions/paper_sec4.toml"],
    # the issue's own measure: the planning_time_s a fresh process reports (pyproj's import inside)
    "plan twenty_ha --json": ["plan", "missions/twenty_ha.toml", "--json"],
    "plan km --json": ["plan", "{km}", "--json"],
    "plan km1000 --json": ["plan", "{km1000}", "--json"],
    "compare twenty_ha": ["compare", "missions/twenty_ha.toml"],
    "export split --sortie 2": ["export", "{split}", "--sortie", "2", "--format", "plan", "-o", os.devnull],
    "resume split --sortie 2": ["resume", "{split}", "--sortie", "2", "--from-item", "40"],
}


def _command(root: Path, argv: list[str]) -> tuple[float, float, float | None]:
    """Wall and CPU seconds of ``python -m gcs_planner ARGV`` run from ``root`` (its own code),
    and with ``--json`` the ``planning_time_s`` it reports."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(root)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "gcs_planner", *argv]
    out = subprocess.run(cmd, cwd=root, env=env, capture_output=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    planning = float(json.loads(out.stdout)["planning_time_s"]) if "--json" in argv else None
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), planning


def run_commands(roots: dict[str, Path], repeat: int, files: dict[str, str]) -> dict[str, dict[str, float]]:
    """Each command's best wall and CPU over ``repeat`` runs, per code tree, the trees alternating,
    and the least and median ``planning_time_s`` of those that report it (``files``: the
    temporary mission files by placeholder)."""
    out: dict[str, dict[str, float]] = {}
    for name, template in COMMANDS.items():
        argv = [files.get(a, a) for a in template]
        for root in roots.values():
            _command(root, argv)  # warm-up: bytecode written, files in the page cache
        runs: dict[str, list[tuple[float, float, float | None]]] = {label: [] for label in roots}
        for _ in range(repeat):
            for label, root in roots.items():
                runs[label].append(_command(root, argv))
        out[name] = {}
        for label, rs in runs.items():
            out[name][f"{label}_wall_s"] = min(w for w, _, _ in rs)
            out[name][f"{label}_cpu_s"] = min(c for _, c, _ in rs)
            planning = [p for _, _, p in rs if p is not None]
            if planning:
                out[name][f"{label}_planning_min_s"] = min(planning)
                out[name][f"{label}_planning_median_s"] = statistics.median(planning)
    return out


def _fastest(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row from repeated runs of a case: each time (stage, whole, bare route) its minimum, the
    peak memory its maximum."""
    row = dict(runs[0])
    for key in ("stages_s", "stages_cpu_s"):
        row[key] = {s: min(r[key][s] for r in runs) for s in runs[0][key]}
    for key in ("whole_s", "whole_cpu_s", "bare_route_s"):
        row[key] = min(r[key] for r in runs)
    row["peak_rss_mb"] = max(r["peak_rss_mb"] for r in runs)  # memory: the worst run
    row["ratio"] = row["whole_s"] / row["bare_route_s"]
    row["f2c"] = row["whole_s"] / F2C_BARE_KM2_S if row["case"] == "km" else None
    row["runs"] = len(runs)
    return row


def _exponent(rows: dict[str, dict[str, Any]], a: str, b: str, x: str, y: str = "whole_s") -> float | None:
    if a not in rows or b not in rows:
        return None
    ya, yb = rows[a][y], rows[b][y]
    xa, xb = rows[a][x], rows[b][x]
    return math.log(yb / ya) / math.log(xb / xa)


def _growth(rows: dict[str, dict[str, Any]], y: str = "whole_s") -> dict[str, float | None]:
    """Growth exponents of ``y`` with area (bare squares) and with trees (1 km², 250 -> 1,000 -> 2,000)."""
    return {
        "area_20ha_to_1km2": _exponent(rows, "sq20ha", "km", "area_m2", y),
        "area_1km2_to_5km2": _exponent(rows, "km", "5km2", "area_m2", y),
        "area_20ha_to_5km2": _exponent(rows, "sq20ha", "5km2", "area_m2", y),
        "obstacles_250_to_1000": _exponent(rows, "km250", "km1000", "obstacles", y),
        "obstacles_1000_to_2000": _exponent(rows, "km1000", "km2000", "obstacles", y),
    }


def _runs(script: Path, name: str, repeat: int) -> list[dict[str, Any]]:
    env = {**os.environ, "PYTHONPATH": str(script.parents[1])}
    cmd = [sys.executable, str(script), "--one", name]
    return [
        json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout)
        for _ in range(repeat)
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join([*CASES, "cli"]), help="comma-separated: " + ", ".join([*CASES, "cli"]))
    ap.add_argument("--json", help="also write the results to this file")
    ap.add_argument("--repeat", type=int, default=1, help="run each case N times, keep each time's minimum")
    ap.add_argument("--base", type=Path, help="a checkout of the code before, run alternately: the before columns")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # child process: one case, JSON on stdout
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_case(args.one)))
        return 0
    rows: dict[str, dict[str, Any]] = {}
    before: dict[str, dict[str, Any]] = {}
    head = f"{'case':8} {'ha':>7} {'obst':>5} " + " ".join(f"{s:>8}" for s in STAGES)
    head += f" {'whole':>8} {'cpu':>8} {'bare rt':>8} {'ratio':>6} {'MB':>6}"
    print(head + (f" {'before':>8} {'bef cpu':>8} {'bef MB':>6}" if args.base else ""))
    names = args.cases.split(",")
    for name in (n for n in names if n != "cli"):
        runs, base_runs = [], []
        for _ in range(args.repeat):  # the two trees alternate, so that both see the same load
            runs += _runs(Path(__file__).resolve(), name, 1)
            if args.base:
                base_runs += _runs(args.base.resolve() / "bench" / "pipeline.py", name, 1)
        r = rows[name] = _fastest(runs)
        cells = " ".join(f"{r['stages_s'].get(s, 0.0):8.3f}" for s in STAGES)
        line = (
            f"{name:8} {r['area_m2'] / 1e4:7.1f} {r['obstacles']:5d} {cells} {r['whole_s']:8.3f} "
            f"{r['whole_cpu_s']:8.3f} {r['bare_route_s']:8.3f} {r['ratio']:6.2f} {r['peak_rss_mb']:6.0f}"
        )
        if base_runs:
            b = before[name] = _fastest(base_runs)
            line += f" {b['whole_s']:8.3f} {b['whole_cpu_s']:8.3f} {b['peak_rss_mb']:6.0f}"
        print(line)
    commands = {}
    if "cli" in names:
        roots = {"new": ROOT, **({"before": args.base.resolve()} if args.base else {})}
        for size, trees in ((1000.0, 0), (1000.0, 1000)):
            assert tomllib.loads(square_text(size, trees)) == square(size, trees), "the square's file reads back as it"
        with tempfile.TemporaryDirectory() as tmp:
            files = {}
            texts = {"split": split_text(), "km": square_text(1000.0), "km1000": square_text(1000.0, 1000)}
            for key, text in texts.items():
                files["{" + key + "}"] = str(Path(tmp) / f"{key}.toml")
                Path(files["{" + key + "}"]).write_text(text, encoding="utf-8")
            commands = run_commands(roots, args.repeat, files)
        print()
        for name, t in commands.items():
            line = f"gcs-plan {name}: {t['new_wall_s']:.3f} s wall, {t['new_cpu_s']:.3f} s CPU"
            if "new_planning_min_s" in t:
                line += f", planning_time_s {t['new_planning_min_s']:.3f} (median {t['new_planning_median_s']:.3f})"
            if args.base:
                line += f"   before: {t['before_wall_s']:.3f} s wall, {t['before_cpu_s']:.3f} s CPU"
                if "before_planning_min_s" in t:
                    line += f", {t['before_planning_min_s']:.3f} (median {t['before_planning_median_s']:.3f})"
            print(line)
    growth = _growth(rows)
    shown = ", ".join(f"{k} {v:.2f}" for k, v in growth.items() if v is not None)
    print("\ngrowth exponents (whole time):", shown)
    growth_cpu = _growth(rows, "whole_cpu_s")
    print("growth exponents (whole CPU):", ", ".join(f"{k} {v:.2f}" for k, v in growth_cpu.items() if v is not None))
    if "km" in rows:
        print(f"1 km² bare whole plan / Fields2Cover's bare path ({F2C_BARE_KM2_S} s): {rows['km']['f2c']:.2f}")
    if args.json:
        out = {"cases": rows, "growth": growth, "growth_cpu": growth_cpu, "commands": commands}
        if before:
            out["before"] = {"cases": before, "growth": _growth(before), "growth_cpu": _growth(before, "whole_cpu_s")}
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
