"""Work items that do not need each other's results, in two threads.

shapely's overlays and numpy's array operations release the GIL, so on a machine with two
cores a second thread runs them while the first goes on (coverage's chunks of passes).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

__all__ = ["in_two_threads"]

T = TypeVar("T")
A = TypeVar("A")

_AHEAD = 4  # items begun beyond the one the caller waits for, at most (results held: one more)


class _Work(Generic[A, T]):
    """The items, each handed to whichever of the two threads is free first, and their results."""

    def __init__(self, fn: Callable[[A], T], items: list[A]) -> None:
        self.fn, self.items = fn, items
        self.lock = threading.Condition()
        self.results: dict[int, tuple[T | None, BaseException | None]] = {}
        self.begun = 0  # items handed out so far
        self.wanted = 0  # the item the caller waits for
        self.stopped = False

    def take(self) -> int | None:
        """The next item, if it may begin now (call under ``lock``)."""
        if self.stopped or self.begun >= len(self.items) or self.begun > self.wanted + _AHEAD:
            return None
        self.begun += 1
        return self.begun - 1

    def work(self, i: int, kept: type[BaseException]) -> None:
        """Item ``i``'s result, or what it raised (of ``kept``), kept for the caller."""
        try:
            out: tuple[T | None, BaseException | None] = (self.fn(self.items[i]), None)
        except kept as exc:  # handed to the caller in the item's turn
            out = (None, exc)
        with self.lock:
            self.results[i] = out
            self.lock.notify_all()

    def helper(self) -> None:
        """The second thread: the next item whenever it is free, until none is left or the caller stops."""
        while True:
            with self.lock:
                i = self.take()
                while i is None:
                    if self.stopped or self.begun >= len(self.items):
                        return
                    self.lock.wait()
                    i = self.take()
            self.work(i, BaseException)  # Ctrl-C and exits too: this thread cannot raise them

    def result(self, k: int) -> tuple[T | None, BaseException | None]:
        """Item ``k``'s outcome; while the other thread works on it, this one takes the next items."""
        while True:
            with self.lock:
                self.wanted = k
                self.lock.notify_all()  # the helper may begin further items now
                if k in self.results:
                    return self.results.pop(k)
                i = self.take()
                if i is None:
                    self.lock.wait()
                    continue
            self.work(i, Exception)  # Ctrl-C and exits raised at once, not in the item's turn


def in_two_threads(fn: Callable[[A], T], items: Iterable[A]) -> Iterator[T]:
    """``fn`` of each of ``items``, in their order, worked by this thread and one other: each
    takes the next item as soon as it is free, so a slow item holds neither thread up (at most
    ``_AHEAD`` items are begun beyond the one the caller waits for).

    Whatever ``fn`` touches in both threads must be read only: a geometry it prepares, or any
    other cache it fills, must be its own item's. An error reaches the caller in its item's turn;
    when the caller stops (done, failed or closed), the other thread finishes its item and ends."""
    work: _Work[A, T] = _Work(fn, list(items))
    if len(work.items) < 2:
        yield from map(fn, work.items)
        return
    # joined below once its item is done; a daemon, so that nothing else waits on it at exit
    other = threading.Thread(target=work.helper, name="gcs-plan helper", daemon=True)
    other.start()
    try:
        for k in range(len(work.items)):
            value, error = work.result(k)
            if error is not None:
                raise error
            yield value  # type: ignore[misc]
    finally:
        with work.lock:
            work.stopped = True
            work.lock.notify_all()
        other.join()
