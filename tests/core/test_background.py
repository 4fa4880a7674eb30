"""Work items in two threads: in order, errors handed over, neither thread held up, the same figures as one."""

import tempfile
import threading
import time
import warnings
from pathlib import Path

import pytest
import shapely

from gcs_planner.core import background
from gcs_planner.core import coverage as coverage_module
from gcs_planner.core.background import in_two_threads
from gcs_planner.core.coverage import skip_area
from gcs_planner.core.segments import Line
from gcs_planner.corpus import random_field
from gcs_planner.pipeline import Stages, coverage_of
from gcs_planner.spec import load_mission

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def test_an_error_in_either_thread_reaches_the_caller_in_order():
    def fn(i: int) -> int:
        if i == 3:  # whichever thread takes it
            raise ValueError(f"item {i}")
        return i

    results = in_two_threads(fn, range(6))
    assert [next(results) for _ in range(3)] == [0, 1, 2]
    with pytest.raises(ValueError, match="item 3"):
        next(results)
    assert not _helpers()


@pytest.mark.parametrize("n", [0, 1, 2, 5, 8])
def test_in_two_threads_keeps_the_order_and_both_threads_work(n):
    second_done = threading.Event()

    def fn(i: int) -> tuple[int, int]:
        if i == 0 and n > 1:  # done only once the other thread has done item 1
            assert second_done.wait(5.0), "no second thread took item 1"
        time.sleep(0.002 * (i % 3))  # uneven items: the threads take them in no fixed pattern
        if i == 1:
            second_done.set()
        return i * i, threading.get_ident()

    out = list(in_two_threads(fn, range(n)))
    assert [v for v, _ in out] == [i * i for i in range(n)]
    assert len({t for _, t in out}) == min(n, 2)
    assert not _helpers()


def test_ctrl_c_in_the_callers_item_is_raised_at_once_not_held_for_its_turn():
    """An item the caller runs ahead raises KeyboardInterrupt while the other thread's earlier
    item still runs (and then fails): the interrupt reaches the caller, not the earlier error."""
    caller = threading.get_ident()
    helper_began, interrupted = threading.Event(), threading.Event()

    def fn(i: int) -> int:
        if threading.get_ident() != caller:  # the earlier item: fails once the interrupt is raised
            helper_began.set()
            assert interrupted.wait(5.0)
            raise ValueError(f"item {i}")
        if i == 0:  # the caller took the first item: it lets the other thread take the next
            assert helper_began.wait(5.0)
            return 0
        interrupted.set()
        raise KeyboardInterrupt

    got: list[int] = []
    with pytest.raises(KeyboardInterrupt):
        got.extend(in_two_threads(fn, range(3)))
    assert got in ([], [0])
    assert not _helpers()


def test_a_slow_item_holds_neither_thread_up():
    """While one thread works on a slow item, the other takes the items after it (two at a
    time in pairs, the next pair would wait for the slow one: this times out)."""
    later_done = threading.Event()
    done: list[int] = []

    def fn(i: int) -> int:
        if i == 0:
            assert later_done.wait(5.0), "items 1 and 2 waited for item 0"
        else:
            done.append(i)
            if {1, 2} <= set(done):
                later_done.set()
        return i

    assert list(in_two_threads(fn, range(4))) == [0, 1, 2, 3]


def test_in_two_threads_begins_at_most_ahead_items_beyond_the_one_waited_for():
    started: list[int] = []
    ahead_done = threading.Event()

    def fn(i: int) -> int:
        started.append(i)
        if i == 0:  # the caller waits for this one while the other thread runs ahead
            assert ahead_done.wait(5.0)
            time.sleep(0.05)  # room for the other thread to begin one too many
            assert max(started) == background._AHEAD
        elif i == background._AHEAD:
            ahead_done.set()
        return i

    assert list(in_two_threads(fn, range(10))) == list(range(10))


def test_a_failing_item_waits_for_the_other_thread_and_raises():
    done = threading.Event()

    def fn(i: int) -> int:
        if i == 0:
            time.sleep(0.01)  # the other thread has begun item 1 by now
            raise ValueError("item 0")
        time.sleep(0.05)
        done.set()
        return i

    with pytest.raises(ValueError, match="item 0"):
        next(in_two_threads(fn, range(2)))
    assert done.is_set() and not _helpers()  # the other item was waited for: no worker left behind


def test_a_caller_that_stops_early_leaves_no_thread_behind():
    results = in_two_threads(lambda i: i, range(50))
    assert next(results) == 0
    results.close()
    assert not _helpers()


def _helpers() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "gcs-plan helper"]


def _sequential(fn, items):
    return map(fn, items)


def _figures(c):
    return (c.target_m2, c.skip_area_m2, c.overlap_area_m2, c.outside_area_m2, c.coverage_pct, c.passes)


@pytest.mark.parametrize("seed", [3, 4, 18, 35])  # holed, u-shaped with a tree row, holed with clusters, clusters
def test_coverage_in_two_threads_is_the_coverage_in_one_to_the_bit(seed, monkeypatch):
    """Random fields of several kinds (clusters, tree rows, holes) with section control: the
    chunks worked in two threads sum to the very same figures as one by one."""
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
    # chunks of one pass (and of four strip gaps): every chunk path in two threads many times over;
    # the figures are per pass and per gap, so the chunking itself changes none of them
    monkeypatch.setattr(coverage_module, "_CHUNK", 1)
    threaded = coverage_of(spec, route, stages.target, stages.problem)
    skip_threaded = skip_area(stages.target, passes, r_p)
    monkeypatch.setattr(coverage_module, "_CHUNK", 16)
    monkeypatch.setattr(coverage_module, "in_two_threads", _sequential)
    alone = coverage_of(spec, route, stages.target, stages.problem)
    assert sum(p.skip_m2 > 0.0 for p in alone.passes) > 2 and len(threaded.passes) > 2  # strip gaps to pair
    assert _figures(threaded) == _figures(alone)
    assert skip_threaded == skip_area(stages.target, passes, r_p)


def _new_cover(spec):
    stages = Stages(spec)
    route = stages.route()
    passes = [(r.pass_index or 0, r.segment) for r in route.segments if r.kind == "pass"]
    return coverage_module._NewCover(stages.target, passes, stages.problem.spray_radius_m)


def test_passes_round_a_detour_get_chunks_of_their_own_and_bare_ones_share():
    """Chunks by weight: the twenty_ha field's few passes round its pond (thousands of arc
    vertices each) are chunks of one or two among chunks of bare passes; a bare square's
    passes go sixteen at a time. Either way the chunks hold every pass once, in order."""
    for name in ("twenty_ha.toml", "paper_sec4.toml"):
        cover = _new_cover(load_mission(MISSIONS / name))
        spans = cover._spans()
        assert [lo for lo, _ in spans] == [0] + [hi for _, hi in spans[:-1]] and spans[-1][1] == len(cover.order)
        assert all(0 < hi - lo <= coverage_module._CHUNK for lo, hi in spans)
    cover = _new_cover(load_mission(MISSIONS / "twenty_ha.toml"))
    sizes = [hi - lo for lo, hi in cover._spans()]
    assert sizes.count(1) >= 3 and max(sizes) == coverage_module._CHUNK
    lines = [(k, Line((2.0 + 4.0 * k, 0.0), (2.0 + 4.0 * k, 160.0))) for k in range(40)]
    bare = coverage_module._NewCover(shapely.box(0.0, 0.0, 160.0, 160.0), lines, 2.0)
    assert bare._spans() == [(0, 16), (16, 32), (32, 40)]
