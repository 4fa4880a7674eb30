"""bench/instructions.py's reading of callgrind's output: each library's own instructions."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_instructions", ROOT / "bench" / "instructions.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CALLGRIND = """\
version: 1
creator: callgrind-3.19.0
events: Ir
ob=(1) /venv/shapely.libs/libgeos-d1e818bb.so.3.14.1
fl=(1) ???
fn=(1) geos::overlay
0 100
+2 20
cob=(2) /pyenv/lib/libpython3.11.so.1.0
cfi=(2) ???
cfn=(2) _PyEval_EvalFrameDefault
calls=3 0
0 5000
ob=(2)
fl=(2)
fn=(2)
0 40
* 2
cob=(1)
cfn=(1)
calls=1 0
0 120
ob=(3) /venv/numpy/_core/_multiarray_umath.cpython-311-x86_64-linux-gnu.so
fn=(3) ufunc_generic_fastcall
-1 7
ob=(4) /usr/lib/x86_64-linux-gnu/libfoo.so
fn=(4) foo
0 1
"""


def test_each_library_gets_its_own_instructions_not_its_calls():
    """A call's line is the callee's inclusive cost, counted where the callee runs, never twice."""
    counts = _bench()._by_library(CALLGRIND)
    assert counts == {"GEOS": 120, "interpreter": 42, "numpy": 7, "other": 1}
