"""Progress shown: a bar rewritten in place on a terminal, plain lines when piped (at most one a
second), JSON lines; the loop that reads a link into a ``progress.Tracker`` (planning stage lines: ``stage_lines``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import IO, TYPE_CHECKING

from ..errors import LinkTimeout
from ..mavlink.messages import Heartbeat, StatusText
from .progress import Progress, Tracker, from_mavlink

if TYPE_CHECKING:
    from ..mavlink.link import Link
    from ..mavlink.session import Vehicle

__all__ = ["ProgressOutput", "Outcome", "follow"]


# -- output -------------------------------------------------------------------------------------
class ProgressOutput:
    """Writes progress to ``stream``: ``mode`` "bar" (a terminal: one line rewritten in place), "lines"
    (piped: a line when the item changes, at most one per ``every_s``) or "json" (the same lines as
    JSON objects, one per line)."""

    def __init__(self, stream: IO[str], mode: str, every_s: float = 1.0) -> None:
        if mode not in ("bar", "lines", "json", "off"):
            raise ValueError(f"mode must be bar, lines, json or off, got {mode!r}")
        self.stream, self.mode, self.every_s = stream, mode, every_s
        self._last_t: float | None = None
        self._last_item: int | None = None
        self._last_line = ""
        self._bar = ""

    @classmethod
    def auto(cls, stream: IO[str], as_json: bool) -> ProgressOutput:
        """JSON lines with ``--json``, a bar on a terminal, plain lines otherwise."""
        if as_json:
            return cls(stream, "json")
        return cls(stream, "bar" if stream.isatty() else "lines")

    def show(self, p: Progress, now_s: float, force: bool = False) -> None:
        if self.mode == "off":
            return
        if self.mode == "bar":
            if force or self._last_t is None or now_s - self._last_t >= 0.1:
                self._draw(p)
                self._last_t = now_s
            return
        changed = p.item != self._last_item
        due = self._last_t is None or now_s - self._last_t >= self.every_s
        if force or (due and (changed or self._last_t is None or now_s - self._last_t >= 10.0 * self.every_s)):
            line = json.dumps(p.to_json()) if self.mode == "json" else p.line()
            if force and line == self._last_line:
                return  # the last state, already written
            self._write(line)
            self._last_t, self._last_item, self._last_line = now_s, p.item, line

    def text(self, text: str) -> None:
        """A message from the vehicle (STATUSTEXT), on its own line."""
        if self.mode == "off":
            return
        if self.mode == "json":
            self._write(json.dumps({"type": "status", "text": text}))
            return
        self._clear()
        self._write(f"vehicle: {text}")

    def end(self, p: Progress | None, now_s: float) -> None:
        """The last state, always shown; a bar ends its line."""
        if p is not None:
            self.show(p, now_s, force=True)
        if self.mode == "bar" and self._bar:
            self.stream.write("\n")
            self.stream.flush()
            self._bar = ""

    def _draw(self, p: Progress) -> None:
        width = 24
        frac = (p.sprayed_pct or 0.0) / 100.0 if p.sprayed_pct is not None else _item_frac(p)
        fill = int(round(width * min(max(frac, 0.0), 1.0)))
        line = f"[{'#' * fill}{'.' * (width - fill)}] {p.line()}"
        pad = max(0, len(self._bar) - len(line))
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()
        self._bar = line

    def _clear(self) -> None:
        if self.mode == "bar" and self._bar:
            self.stream.write("\r" + " " * len(self._bar) + "\r")
            self._bar = ""

    def _write(self, line: str) -> None:
        self.stream.write(line + "\n")
        self.stream.flush()


def _item_frac(p: Progress) -> float:
    return 0.0 if not p.items or p.item is None else p.item / p.items


# -- the loop on a link -------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Outcome:
    """How a followed mission ended: its last item reached or not, and the vehicle's last words."""

    completed: bool
    last_item: int | None
    rtl: bool
    texts: tuple[str, ...]


def follow(
    link: Link,
    vehicle: Vehicle,
    tracker: Tracker,
    out: ProgressOutput,
    timeout_s: float,
    *,
    until_disarmed: bool = True,
) -> Outcome:
    """Read the link into ``tracker`` and ``out`` until the vehicle, once armed, disarms (the
    mission flown, or landed after an RTL). Raises LinkTimeout after ``timeout_s``."""
    end = link.now() + timeout_s
    was_armed = False
    texts: list[str] = []
    while link.now() < end:
        m = link.recv(0.2)
        now = link.now()
        if m is None or (m.get_srcSystem(), m.get_srcComponent()) != vehicle.target:
            continue
        ev = from_mavlink(m)
        if ev is None:
            continue
        tracker.feed(ev, now)
        if isinstance(ev, StatusText):
            texts.append(ev.text)
            out.text(ev.text)
        p = tracker.state(now)
        out.show(p, now)
        if isinstance(ev, Heartbeat) and until_disarmed:
            # disarmed after being seen armed, or after its last item or an RTL (a fast simulated
            # flight can land between two 1 Hz heartbeats)
            if not p.armed and (was_armed or p.done or p.rtl):
                out.end(p, now)
                return Outcome(p.done, p.item, p.rtl, tuple(texts))
            was_armed = was_armed or p.armed
    out.end(None, link.now())
    raise LinkTimeout(f"the mission did not end within {timeout_s:g} s")
