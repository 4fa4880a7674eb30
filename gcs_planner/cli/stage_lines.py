"""Planning stage lines: one line per stage on a terminal, nothing when piped (a module of its
own: ``plan`` needs it without the MAVLink progress machinery beside it)."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import IO

__all__ = ["stage_line"]


def stage_line(stream: IO[str] | None = None) -> Callable[[str], None]:
    """A ``say(text)`` that prints one line per planning stage on a terminal (stderr by default,
    looked up at the call: a test's captured stream may have been closed since), nothing otherwise."""
    stream = sys.stderr if stream is None else stream
    on = stream.isatty()

    def say(text: str) -> None:
        if on:
            stream.write(f"gcs-plan: {text}\n")
            stream.flush()

    return say
