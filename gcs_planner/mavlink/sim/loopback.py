"""A fake-clock link: the ground station's session talking to simulated vehicles and other peers in
one process, with seeded loss and duplication, in milliseconds of real time (a ``session.Transport``)."""

from __future__ import annotations

import heapq
import random
from collections.abc import Callable
from dataclasses import dataclass, field

from ..messages import Inbound, Message, Received
from .vehicle import Outgoing, VehicleCore, strip_to_mavlink1

__all__ = ["Loopback", "Scripted"]

GCS = (255, 190)


@dataclass
class Scripted:
    """Another party on the link: at each (time, message, target) it sends that message as ``src``
    (another ground station, a companion computer, a gimbal); it answers nothing."""

    src: tuple[int, int]
    script: list[tuple[float, Inbound, tuple[int, int] | None]]
    heartbeat: Inbound | None = None  # sent once a second when given
    heard: list[Received] = field(default_factory=list)
    _next_beat: float = 0.0

    def tick(self, now: float) -> list[Outgoing]:
        out = [Outgoing(m, target) for at, m, target in self.script if at <= now]
        self.script = [s for s in self.script if s[0] > now]
        if self.heartbeat is not None and now >= self._next_beat:
            self._next_beat = now + 1.0
            out.append(Outgoing(self.heartbeat, None))
        return out


class Loopback:
    """Everyone on one shared medium (like a radio or a UDP broadcast): every message reaches every
    other party, after ``latency_s``, each copy lost with probability ``loss`` and doubled with
    ``duplicate``. ``outages`` are (start, end) times when nothing gets through."""

    def __init__(
        self,
        vehicles: list[VehicleCore],
        others: list[Scripted] = (),  # type: ignore[assignment]
        *,
        loss: float = 0.0,
        duplicate: float = 0.0,
        latency_s: float = 0.002,
        seed: int = 0,
        outages: list[tuple[float, float]] = (),  # type: ignore[assignment]
        tick_s: float = 0.01,
        beat_s: float = 1.0,
    ) -> None:
        self.us = GCS
        self.vehicles = list(vehicles)
        self.others = list(others)
        self.loss, self.duplicate, self.latency_s = loss, duplicate, latency_s
        self.rng = random.Random(seed)
        self.outages = list(outages)
        self.tick_s, self.beat_s = tick_s, beat_s
        self.t = 0.0
        self._next_tick = 0.0
        self._next_beat = 0.0
        self._queue: list[tuple[float, int, Received, object]] = []  # (due, order, message, recipient)
        self._order = 0
        self._inbox: list[Received] = []
        self.sent: list[Received] = []  # everything we sent, for the tests to inspect
        self.on_tick: Callable[[float], None] | None = None
        # copies of a message to deliver (0 drops it, 2 doubles it), for scenario tests; None: the dice
        self.tamper: Callable[[Received, object], int | None] | None = None

    # -- Transport --------------------------------------------------------------------------------
    def now(self) -> float:
        return self.t

    def send(self, msg: Message, target: tuple[int, int], mavlink1: bool = False) -> None:
        rx = Received(strip_to_mavlink1(msg) if mavlink1 else msg, self.us, target, mavlink1)
        self.sent.append(rx)
        self._broadcast(rx, sender=None)

    def receive(self, timeout_s: float) -> Received | None:
        end = self.t + max(0.0, timeout_s)
        while True:
            self._deliver()
            if self._inbox:
                return self._inbox.pop(0)
            if self.t >= end:
                return None
            self._advance(end)

    def sleep(self, seconds: float) -> None:
        end = self.t + seconds
        while self.t < end:
            self._deliver()
            self._advance(end)
        self._deliver()

    # -- the medium -------------------------------------------------------------------------------
    def _down(self, at: float) -> bool:
        return any(a <= at < b for a, b in self.outages)

    def _broadcast(self, rx: Received, sender: object) -> None:
        for party in [*self.vehicles, *self.others, self]:
            if party is sender:
                continue
            forced = self.tamper(rx, party) if self.tamper is not None else None
            if forced is not None:
                copies = forced
            elif self._down(self.t) or self.rng.random() < self.loss:
                continue
            else:
                copies = 2 if self.rng.random() < self.duplicate else 1
            for _ in range(copies):
                self._order += 1
                heapq.heappush(self._queue, (self.t + self.latency_s, self._order, rx, party))

    def _emit(self, party: object, out: list[Outgoing]) -> None:
        for o in out:
            src = party.id if isinstance(party, VehicleCore) else party.src  # type: ignore[attr-defined]
            v1 = isinstance(party, VehicleCore) and party.mavlink1 is not None
            msg = strip_to_mavlink1(o.msg) if v1 else o.msg
            self._broadcast(Received(msg, src, o.target, v1), sender=party)

    def _deliver(self) -> None:
        while self._queue and self._queue[0][0] <= self.t:
            _, _, rx, party = heapq.heappop(self._queue)
            if party is self:
                self._inbox.append(rx)
            elif isinstance(party, VehicleCore):
                self._emit(party, party.receive(rx, self.t))
            elif isinstance(party, Scripted):
                party.heard.append(rx)

    def _advance(self, end: float) -> None:
        nxt = min(end, self._next_tick, self._queue[0][0] if self._queue else end)
        self.t = max(self.t, nxt)
        if self.t >= self._next_tick:
            self._next_tick = self.t + self.tick_s
            for v in self.vehicles:
                self._emit(v, v.tick(self.t))
            for o in self.others:
                self._emit(o, o.tick(self.t))
            if self.t >= self._next_beat:
                self._next_beat = self.t + self.beat_s
                for v in self.vehicles:
                    self._emit(v, [v.heartbeat()])
            if self.on_tick is not None:
                self.on_tick(self.t)
