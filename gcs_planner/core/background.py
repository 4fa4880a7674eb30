"""Work items that do not need each other's results, two at a time in two threads.

shapely's overlays and numpy's array operations release the GIL, so on a machine with two
cores a second thread runs them while the first goes on (coverage's chunks of passes).
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

__all__ = ["in_pairs"]

T = TypeVar("T")
A = TypeVar("A")


class _Pending(Generic[T]):
    """A call running in a thread of its own: ``result()`` waits for it, then gives its result
    or raises what it raised."""

    def __init__(self, fn: Callable[[], T]) -> None:
        self._fn = fn
        self._value: T | None = None
        self._error: BaseException | None = None
        # a daemon: Ctrl-C (which the main thread takes) ends the process without waiting for it
        self._thread = threading.Thread(target=self._run, name="gcs-plan pair", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self._value = self._fn()
        except BaseException as exc:  # handed to the thread that asks for the result
            self._error = exc

    def wait(self) -> None:
        self._thread.join()

    def result(self) -> T:
        self.wait()
        if self._error is not None:
            raise self._error
        return self._value  # type: ignore[return-value]


_NONE: object = object()


def in_pairs(fn: Callable[[A], T], items: Iterable[A]) -> Iterator[T]:
    """``fn`` of each of ``items``, in their order, two at a time: the second of each pair in a
    thread of its own while this one works on the first (only two results are alive at once).

    Whatever ``fn`` touches in both threads must be read only: a geometry it prepares, or any
    other cache it fills, must be its own item's."""
    it = iter(items)
    for first in it:
        second = next(it, _NONE)
        later = None if second is _NONE else _Pending(functools.partial(fn, second))  # type: ignore[arg-type]
        try:
            yield fn(first)
        except (Exception, GeneratorExit):  # the first failed, or the caller stopped: no stray worker
            if later is not None:
                later.wait()
            raise
        if later is not None:
            yield later.result()
