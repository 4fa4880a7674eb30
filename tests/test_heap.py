"""Freed memory goes back to the system between stages (``heap.release_freed_memory``)."""

from __future__ import annotations

import sys

import pytest

from gcs_planner import heap


def _resident_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


@pytest.mark.skipif(
    not sys.platform.startswith("linux") or heap._malloc_trim() is None,
    reason="malloc_trim is glibc's: elsewhere release_freed_memory does nothing",
)
def test_freed_blocks_inside_the_heap_go_back_to_the_system():
    heap.release_freed_memory()  # what earlier tests freed would be reused by the blocks below
    before = _resident_mb()
    blocks = [bytes(2000) for _ in range(20_000)]  # 40 MB of malloc blocks (over pymalloc's 512 B)
    kept = blocks[::50]  # one block in 50 stays: the freed pages lie inside the heap, not at its top
    del blocks
    held = _resident_mb()
    assert held - before > 30.0  # glibc keeps them: what the stages' memory used to pile up on
    assert heap.release_freed_memory()
    assert _resident_mb() < held - 25.0
    assert len(kept) == 400


@pytest.mark.parametrize("error", [OSError, AttributeError, TypeError])  # TypeError: Windows' CDLL(None)
def test_without_glibcs_malloc_trim_nothing_happens(monkeypatch, error):
    def no_library(name):
        raise error("no malloc_trim here")

    monkeypatch.setattr(heap.ctypes, "CDLL", no_library)
    heap._malloc_trim.cache_clear()
    try:
        assert heap.release_freed_memory() is False
    finally:
        heap._malloc_trim.cache_clear()  # the real one again for the tests after this
