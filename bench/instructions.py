"""Benchmark: the instructions a stage of `gcs-plan plan` runs, by library (valgrind's callgrind).

Run: python bench/instructions.py [--cases paper,20ha] [--stage spray] [--base DIR] [--json FILE]

Wall time on a shared machine moves by 30 % or more between runs of the same code; the count of
instructions does not: two runs of one case agree to within about 0.5 % (coverage's chunks run
in two threads, which interleave differently). Each case runs in a process of its own under
``valgrind --tool=callgrind``, twice: through the stage before ``--stage``, and through it. The
difference is the stage's instructions, split by the library they ran in (GEOS, numpy, the
interpreter, libc's malloc...). ``--base DIR`` runs a checkout of the code before (``git
archive``) the same way: the ``before`` columns and the ratio. The cases and stages are
``bench/pipeline.py``'s, run as it runs them (``pipeline.Stages``); instructions are not time
(a GEOS overlay's instruction runs faster than the interpreter's), so state wall times beside
them. Needs valgrind (Debian's package of that name): about 50 times slower than a plain run
(twenty_ha's spray control: two minutes; 1,000 trees: half an hour).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
ORDER = ("route", "spray", "coverage", "mission", "validate")
_LIBS = (  # a library's file name -> the name shown (the first that matches)
    ("libgeos", "GEOS"),
    ("_multiarray_umath", "numpy"),
    ("openblas", "numpy"),
    ("libpython", "interpreter"),
    ("libc.so", "libc (malloc, memcpy)"),
    ("libm.so", "libm"),
    ("libproj", "PROJ"),
    ("sqlite", "PROJ"),
)


def _child(root: str, case: str, through: str) -> None:
    """The stages of ``case`` through ``through`` (``none``: none), in this process, with the
    code at ``root`` (the cases are this checkout's, so that both codes plan the same fields)."""
    sys.path.insert(0, root)
    import functools

    import gcs_planner  # the code at ``root``, before bench/pipeline.py puts this checkout first

    assert Path(gcs_planner.__file__).resolve().is_relative_to(Path(root).resolve()), gcs_planner.__file__
    sys.path.insert(0, str(ROOT / "bench"))
    from pipeline import CASES  # type: ignore[import-not-found]

    from gcs_planner.mission.validate import validate_bundle
    from gcs_planner.pipeline import Stages, checks_for
    from gcs_planner.spec import parse_mission

    spec = parse_mission(CASES[case][1](), case, ROOT / "missions")
    stages = Stages(spec)
    upto = ORDER.index(through) + 1 if through != "none" else 0
    steps = [
        lambda _: stages.route(),
        lambda route: (stages.target, functools.partial(stages.switched, coverage_next=True)(route))[1],
        lambda sprayed: (stages.coverage(sprayed), sprayed)[1],
        lambda sprayed: (stages.mission(sprayed), sprayed)[1],
        lambda sprayed: validate_bundle(stages.mission(sprayed)[0], checks_for(spec)),  # type: ignore[index]
    ]
    out: Any = None
    for step in steps[:upto]:
        out = step(out)


def _count(root: Path, case: str, through: str) -> Counter[str]:
    """Instructions by library of ``case`` run through the stage ``through`` with the code at ``root``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        # one BLAS thread: its idle threads spin, a count that varies from run to run
        env = {**os.environ, "PYTHONHASHSEED": "0", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        cmd += [str(Path(__file__).resolve()), "--child", str(root), case, through]
        subprocess.run(cmd, check=True, env=env, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return _by_library(out.read_text(errors="replace"))


def _by_library(text: str) -> Counter[str]:
    """Self cost (instructions) per shared object of a callgrind output file."""
    names: dict[str, str] = {}
    out: Counter[str] = Counter()
    current = "?"
    after_call = False
    for line in text.splitlines():
        if line.startswith("ob="):
            m = re.match(r"ob=\((\d+)\)(?: (.*))?", line)
            if m and m.group(2):
                names[m.group(1)] = m.group(2)
            current = names.get(m.group(1), "?") if m else line[3:]
        elif line.startswith("cob="):
            m = re.match(r"cob=\((\d+)\) (.*)", line)
            if m:
                names[m.group(1)] = m.group(2)
        elif line.startswith("calls="):
            after_call = True  # the next cost line is the call's inclusive cost, not this function's
        elif line[:1].isdigit() or line[:1] in "+-*":
            if after_call:
                after_call = False
                continue
            parts = line.split()
            if len(parts) >= 2 and parts[1].isdigit():
                out[_library(current)] += int(parts[1])
    return out


def _library(path: str) -> str:
    name = path.rsplit("/", 1)[-1]
    return next((shown for key, shown in _LIBS if key in name), "other")


def measure(root: Path, case: str, stage: str) -> dict[str, int]:
    """The stage's instructions by library: through it, less through the stage before it."""
    before = ORDER[ORDER.index(stage) - 1] if ORDER.index(stage) else "none"
    a, b = _count(root, case, before), _count(root, case, stage)
    out = {k: b[k] - a.get(k, 0) for k in b}
    out["total"] = sum(out.values())
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default="paper,20ha")
    parser.add_argument("--stage", default="spray", choices=ORDER)
    parser.add_argument("--base", type=Path, help="a checkout of the code before")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(*args.child)
        return 0
    if shutil.which("valgrind") is None:
        print("bench/instructions.py: valgrind is not installed (Debian: apt install valgrind)", file=sys.stderr)
        return 2
    rows: dict[str, Any] = {}
    for case in args.cases.split(","):
        now = measure(ROOT, case, args.stage)
        rows[case] = {"after": now}
        if args.base:
            rows[case]["before"] = measure(args.base.resolve(), case, args.stage)
    libs = sorted({k for r in rows.values() for side in r.values() for k in side if k != "total"})
    print(f"{args.stage}: instructions (millions) by library")
    for case, r in rows.items():
        after, before = r["after"], r.get("before")
        ratio = f"  after / before {after['total'] / before['total']:.4f}" if before else ""
        print(f"\n{case}: {after['total'] / 1e6:,.1f} M{ratio}")
        for lib in sorted(libs, key=lambda k: -after.get(k, 0)):
            line = f"  {lib:24s} {after.get(lib, 0) / 1e6:10.1f} {100 * after.get(lib, 0) / after['total']:5.1f} %"
            if before:
                line += f"   before {before.get(lib, 0) / 1e6:10.1f}"
            print(line)
    if args.json:
        args.json.write_text(json.dumps({"stage": args.stage, "cases": rows}, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
