"""Memory a stage freed, handed back to the system before the next stage runs.

glibc's malloc keeps the pages of freed blocks inside its heaps; only a heap's top goes back
when a block is freed. After section control on 1,000 trees, more than half of the process's
resident memory is freed geometry of this kind, and the next stage's memory is added on top.
``malloc_trim`` gives those pages back. Without glibc (macOS, musl, Windows) this does nothing.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable

__all__ = ["release_freed_memory"]


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError, TypeError):  # no C library to load (Windows: a TypeError), or no malloc_trim
        return None
    trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int  # int malloc_trim(size_t pad)
    out: Callable[[int], int] = trim
    return out


def release_freed_memory() -> bool:
    """Give the free pages of the C heaps back to the system; whether any were given."""
    trim = _malloc_trim()
    return bool(trim(0)) if trim is not None else False
