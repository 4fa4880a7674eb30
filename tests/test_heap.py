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
    before = _resident_mb()
    blocks = [bytes(2000) for _ in range(20_000)]  # 40 MB of malloc blocks (over pymalloc's 512 B)
    kept = blocks[::50]  # one block in 50 stays: the freed pages lie inside the heap, not at its top
    del blocks
    held = _resident_mb()
    assert held - before > 30.0  # glibc keeps them: what the stages' memory used to pile up on
    assert heap.release_freed_memory()
    assert _resident_mb() < held - 25.0
    assert len(kept) == 400
