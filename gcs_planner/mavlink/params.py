"""Setting parameters with PARAM_SET and checking each by its PARAM_VALUE read-back, without I/O.

One parameter at a time, in the order given (ArduPilot hides a group's parameters until its
``*_ENABLE`` is 1, so the enable goes first): PARAM_REQUEST_READ for the value it holds, then,
only when that differs, PARAM_SET until a PARAM_VALUE carries the value asked for. Timeouts resend
the last request; after the retries the exchange fails naming the parameter. A PARAM_VALUE
equal to the value before the set may be a late or doubled answer to the read, so it is not
taken as a refusal until the retries run out; any other value is (the vehicle refused or
clamped it). Nothing but the listed parameters is ever written.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum

from ..errors import LinkTimeout, ParamRejected
from .messages import Message, ParamRequestRead, ParamSet, ParamValue, StatusText
from .protocol import Timing
from .session import Transport, Vehicle

__all__ = ["ParamType", "ParamChange", "ParamResult", "ParamWrite", "write_params", "same_value", "stored"]


class ParamType(IntEnum):
    """MAV_PARAM_TYPE values of the parameters we set."""

    INT8 = 2
    INT16 = 4
    INT32 = 6
    REAL32 = 9


@dataclass(frozen=True, slots=True)
class ParamChange:
    """One parameter to set: its name (at most 16 characters), value and MAV_PARAM_TYPE."""

    name: str
    value: float
    param_type: ParamType

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= 16:
            raise ValueError(f"name must be 1-16 characters, got {self.name!r}")
        if not math.isfinite(self.value):
            raise ValueError(f"value of {self.name} must be finite, got {self.value!r}")
        if self.param_type != ParamType.REAL32 and self.value != round(self.value):
            raise ValueError(f"value of {self.name} must be whole for {self.param_type.name}, got {self.value!r}")


@dataclass(frozen=True, slots=True)
class ParamResult:
    """What the vehicle held before, and holds now (read back)."""

    name: str
    before: float
    after: float

    @property
    def changed(self) -> bool:
        return self.before != self.after


def stored(value: float, param_type: int) -> float:
    """``value`` as a parameter of ``param_type`` holds it: float32, or a whole number."""
    if param_type == ParamType.REAL32:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    return float(round(value))


def same_value(held: float, wanted: float, param_type: int) -> bool:
    """The vehicle's value is the one asked for, as the parameter's type stores it."""
    return stored(held, param_type) == stored(wanted, param_type)


@dataclass
class ParamWrite:
    """The state machine: ``start``, then ``receive`` each message and ``tick`` the clock; each returns
    the messages to send. ``done`` / ``error`` say how it ended, ``results`` what it did."""

    changes: Sequence[ParamChange]
    timing: Timing = Timing()
    done: bool = False
    error: Exception | None = None
    results: list[ParamResult] = field(default_factory=list)
    deadline: float = 0.0
    _k: int = 0
    _phase: str = "read"  # read | set
    _before: float = 0.0
    _tries: int = 0
    _old_echoed: bool = False
    _last: list[Message] = field(default_factory=list)

    @property
    def current(self) -> ParamChange:
        return self.changes[self._k]

    def start(self, now: float) -> list[Message]:
        if not self.changes:
            self.done = True
            return []
        return self._send(now, [ParamRequestRead(self.current.name)])

    def _send(self, now: float, out: list[Message]) -> list[Message]:
        self._last, self._tries, self.deadline = list(out), 0, now + self.timing.timeout_s
        return out

    def _fail(self, message: str) -> None:
        c = self.current
        self.done, self.error = True, ParamRejected(f"parameter {c.name}: {message}{self._so_far()}", c.name)

    def _so_far(self) -> str:
        if not self.results:
            return " (no parameter changed)"
        changed = [r.name for r in self.results if r.changed]
        return f" ({', '.join(changed) or 'none'} changed before it)"

    def _next(self, now: float, after: float) -> list[Message]:
        self.results.append(ParamResult(self.current.name, self._before, after))
        self._k += 1
        self._phase, self._old_echoed = "read", False
        if self._k == len(self.changes):
            self.done = True
            return []
        return self._send(now, [ParamRequestRead(self.current.name)])

    def receive(self, msg: object, now: float) -> list[Message]:
        """Feed one message from the vehicle; answers for other parameters (duplicates, streams) are ignored."""
        if self.done:
            return []
        if isinstance(msg, StatusText) and "denied" in msg.text.lower() and self.current.name in msg.text:
            self._fail(f"the vehicle refused the write ({msg.text.strip()})")
            return []
        if not isinstance(msg, ParamValue) or msg.name != self.current.name:
            return []
        c = self.current
        if self._phase == "read":
            self._before = msg.value
            if same_value(msg.value, c.value, c.param_type):
                return self._next(now, msg.value)
            self._phase = "set"
            return self._send(now, [ParamSet(c.name, float(c.value), int(c.param_type))])
        if same_value(msg.value, c.value, c.param_type):
            return self._next(now, msg.value)
        if same_value(msg.value, self._before, c.param_type):
            self._old_echoed = True  # perhaps the read's answer again: wait for the set's own
            return []
        self._fail(f"set to {c.value:g}, the vehicle holds {msg.value:g} (refused or clamped to its range)")
        return []

    def tick(self, now: float) -> list[Message]:
        """Resend the last request on timeout; give up after the retries."""
        if self.done or now < self.deadline:
            return []
        if self._tries >= self.timing.retries:
            c = self.current
            if self._phase == "read":
                self._fail(
                    f"no PARAM_VALUE after {self.timing.retries} retries of {self.timing.timeout_s:g} s "
                    "(the vehicle has no such parameter, or the link is lost)"
                )
                self.error = LinkTimeout(str(self.error))
            elif self._old_echoed:
                self._fail(f"set to {c.value:g}, the vehicle keeps {self._before:g} (the write was refused)")
            else:
                t = self.timing
                self._fail(f"no PARAM_VALUE after PARAM_SET, {t.retries} retries of {t.timeout_s:g} s")
                self.error = LinkTimeout(str(self.error))
            return []
        self._tries += 1
        self.deadline = now + self.timing.timeout_s
        return list(self._last)


def write_params(
    link: Transport, vehicle: Vehicle, changes: Sequence[ParamChange], timing: Timing = Timing()
) -> list[ParamResult]:
    """Set ``changes`` on ``vehicle`` over ``link`` in order, each verified by its read-back; raise
    ParamRejected (or LinkTimeout) naming the first parameter that does not take."""
    machine = ParamWrite(changes, timing)
    for m in machine.start(link.now()):
        link.send(m, vehicle.target, vehicle.mavlink1)
    while not machine.done:
        rx = link.receive(max(0.0, min(0.05, machine.deadline - link.now())))
        now = link.now()
        out: list[Message] = []
        if rx is not None and rx.for_us(vehicle.target, link.us):
            out = machine.receive(rx.msg, now)
        out += machine.tick(now)
        for m in out:
            link.send(m, vehicle.target, vehicle.mavlink1)
    if machine.error is not None:
        raise machine.error
    return machine.results
