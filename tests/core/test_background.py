"""Work items two at a time in two threads: results in order, errors handed over, the same figures as one thread."""

import tempfile
import threading
import time
import warnings
from pathlib import Path

import pytest

from gcs_planner.core import coverage as coverage_module
from gcs_planner.core.background import in_pairs
from gcs_planner.core.coverage import skip_area
from gcs_planner.corpus import random_field
from gcs_planner.pipeline import Stages, coverage_of
from gcs_planner.spec import load_mission


def test_an_error_in_either_thread_reaches_the_caller_in_order():
    def fn(i: int) -> int:
        if i == 3:  # the second of a pair: raised in the other thread
            raise ValueError(f"item {i}")
        return i

    results = in_pairs(fn, range(6))
    assert [next(results) for _ in range(3)] == [0, 1, 2]
    with pytest.raises(ValueError, match="item 3"):
        next(results)


@pytest.mark.parametrize("n", [0, 1, 2, 5, 8])
def test_in_pairs_keeps_the_order_and_works_each_second_item_in_another_thread(n):
    here = threading.get_ident()
    out = list(in_pairs(lambda i: (i * i, threading.get_ident()), range(n)))
    assert [v for v, _ in out] == [i * i for i in range(n)]
    assert all((t == here) == (i % 2 == 0) for i, (_, t) in enumerate(out))


def test_in_pairs_works_ahead_by_one_pair_at_most():
    started: list[int] = []
    results = in_pairs(lambda i: started.append(i) or i, range(6))
    assert next(results) == 0 and set(started) <= {0, 1}  # the first pair only (1 may not have begun)
    assert next(results) == 1 and next(results) == 2 and {0, 1, 2} <= set(started) <= {0, 1, 2, 3}


def test_a_failing_first_item_waits_for_its_pair_and_raises():
    done = threading.Event()

    def fn(i: int) -> int:
        if i == 0:
            raise ValueError("item 0")
        time.sleep(0.01)
        done.set()
        return i

    with pytest.raises(ValueError, match="item 0"):
        next(in_pairs(fn, range(2)))
    assert done.is_set()  # the second was waited for: no worker left behind


def _sequential(fn, items):
    return map(fn, items)


def _figures(c):
    return (c.target_m2, c.skip_area_m2, c.overlap_area_m2, c.outside_area_m2, c.coverage_pct, c.passes)


@pytest.mark.parametrize("seed", [3, 4, 18, 35])  # holed, u-shaped with a tree row, holed with clusters, clusters
def test_coverage_in_two_threads_is_the_coverage_in_one_to_the_bit(seed, monkeypatch):
    """Random fields of several kinds (clusters, tree rows, holes) with section control: the
    chunks worked two at a time in two threads sum to the very same figures as one by one."""
    rf = random_field(seed)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "field.toml"
        path.write_text(rf.toml)
        for name, text in rf.side_files.items():
            (Path(tmp) / name).write_text(text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            spec = load_mission(path)
    stages = Stages(spec)
    route, _ = stages.sprayed(stages.route(), "section")
    passes = [(r.pass_index or 0, r.segment) for r in route.segments if r.kind == "pass"]
    r_p = stages.problem.spray_radius_m
    # chunks of one pass (and of four strip gaps): every chunk path in pairs many times over;
    # the figures are per pass and per gap, so the chunking itself changes none of them
    monkeypatch.setattr(coverage_module, "_CHUNK", 1)
    threaded = coverage_of(spec, route, stages.target, stages.problem)
    skip_threaded = skip_area(stages.target, passes, r_p)
    monkeypatch.setattr(coverage_module, "_CHUNK", 16)
    monkeypatch.setattr(coverage_module, "in_pairs", _sequential)
    alone = coverage_of(spec, route, stages.target, stages.problem)
    assert sum(p.skip_m2 > 0.0 for p in alone.passes) > 2 and len(threaded.passes) > 2  # strip gaps to pair
    assert _figures(threaded) == _figures(alone)
    assert skip_threaded == skip_area(stages.target, passes, r_p)
