"""The ground station's side of the MAVLink mission protocol, without I/O.

Each transfer is a state machine: feed it the messages that arrive (``receive``) and the clock
(``tick``); it returns the messages to send, and ``done`` / ``result`` / ``error`` say how it
ended. Timeouts and retries are constructor arguments (the protocol's defaults: 1.5 s, 5 retries).
Requests that arrive out of order or twice are answered; unrelated messages are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import LinkTimeout, MissionRejected
from ..mission.items import MissionItem
from .messages import RESULT_TEXT, Ack, ClearAll, Count, ItemInt, Message, Request, RequestList, Result

__all__ = ["Timing", "Upload", "Download", "Clear", "TYPE_NAMES"]

TYPE_NAMES = {0: "mission", 1: "fence", 2: "rally"}


@dataclass(frozen=True, slots=True)
class Timing:
    """How long to wait for the peer, and how often to ask again."""

    timeout_s: float = 1.5
    retries: int = 5


@dataclass
class _Transfer:
    mission_type: int
    timing: Timing
    done: bool = False
    error: Exception | None = None
    opaque_id: int = 0
    deadline: float = 0.0
    tries: int = 0
    resend: list[Message] = field(default_factory=list)

    def start(self, now: float) -> list[Message]:
        """The opening message(s) of the transfer."""
        raise NotImplementedError

    def receive(self, msg: Message, now: float) -> list[Message]:
        """Feed one message from the peer; the answers to send."""
        raise NotImplementedError

    def _arm(self, now: float, out: list[Message]) -> list[Message]:
        """Send ``out``, remember it for a resend, and restart the timer."""
        self.resend = list(out)
        self.tries = 0
        self.deadline = now + self.timing.timeout_s
        return out

    def tick(self, now: float) -> list[Message]:
        """Resend the last message on timeout; give up after the retries."""
        if self.done or now < self.deadline:
            return []
        if self.tries >= self.timing.retries:
            self._fail(
                LinkTimeout(
                    f"{TYPE_NAMES.get(self.mission_type, '?')} transfer: no answer after "
                    f"{self.timing.retries} retries of {self.timing.timeout_s:g} s"
                )
            )
            return []
        self.tries += 1
        self.deadline = now + self.timing.timeout_s
        return list(self.resend)

    def _fail(self, exc: Exception) -> None:
        self.done, self.error = True, exc

    def _rejected(self, ack: Ack, capacity: int | None, what: str) -> MissionRejected:
        text = RESULT_TEXT.get(ack.result, f"result {ack.result}")
        if ack.result == Result.NO_SPACE and capacity is not None:
            text = f"no space: the vehicle takes {capacity} {TYPE_NAMES.get(self.mission_type, '')} items"
        return MissionRejected(
            f"{what} rejected: {text} (MISSION_ACK {ack.result})", ack.result, self.mission_type, capacity
        )

    def cancel(self, now: float) -> list[Message]:
        """Stop, telling the peer."""
        if self.done:
            return []
        self._fail(MissionRejected("cancelled", Result.OPERATION_CANCELLED, self.mission_type))
        return [Ack(Result.OPERATION_CANCELLED, self.mission_type)]


class Upload(_Transfer):
    """MISSION_COUNT, then answer every MISSION_REQUEST(_INT) with its item, until MISSION_ACK.

    ``capacity_hint`` is read from the vehicle's STATUSTEXT (ArduPilot: "Only N items are
    supported") by the caller and reported with a NO_SPACE refusal.
    """

    def __init__(self, items: list[MissionItem], mission_type: int, timing: Timing = Timing()) -> None:
        super().__init__(mission_type, timing)
        self.items = [it for it in items]
        self.requested: set[int] = set()
        self.capacity_hint: int | None = None
        self.final_ack_lost = False

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [Count(len(self.items), self.mission_type)])

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done or getattr(msg, "mission_type", None) != self.mission_type:
            return []
        if isinstance(msg, Request):
            if not 0 <= msg.seq < len(self.items):
                return []  # a request for an item we do not have: the vehicle is confused, wait for its ack
            self.requested.add(msg.seq)
            return self._arm(now, [ItemInt(self.items[msg.seq])])
        if isinstance(msg, Ack):
            if msg.result == Result.ACCEPTED:
                if len(self.requested) < len(self.items):
                    self._fail(
                        MissionRejected(
                            f"{TYPE_NAMES[self.mission_type]} upload: the vehicle accepted after requesting only "
                            f"{len(self.requested)} of {len(self.items)} items",
                            Result.ERROR,
                            self.mission_type,
                        )
                    )
                    return []
                self.done, self.opaque_id = True, msg.opaque_id
                return []
            self._fail(self._rejected(msg, self.capacity_hint, f"{TYPE_NAMES[self.mission_type]} upload"))
        return []

    def tick(self, now: float) -> list[Message]:
        """On timeout resend MISSION_COUNT (nothing requested yet) or the final item (its ack is
        missing); in between, the vehicle drives the transfer by asking again: an item it did not
        ask for would be taken as the next one by some autopilots (MAVSDK's server appends every
        item it receives), so none is resent unasked. Each timeout still counts as a retry."""
        in_between = bool(self.requested) and len(self.requested) < len(self.items) and not self.final_sent
        if in_between and not self.done and now >= self.deadline:
            saved, self.resend = self.resend, []
            out = super().tick(now)
            self.resend = saved
        else:
            out = super().tick(now)
        if self.done and isinstance(self.error, LinkTimeout) and len(self.requested) == len(self.items):
            self.final_ack_lost = True  # every item went out; only the vehicle's ack is missing
        return out

    @property
    def final_sent(self) -> bool:
        return bool(self.items) and (len(self.items) - 1) in self.requested


class Download(_Transfer):
    """MISSION_REQUEST_LIST, MISSION_COUNT, then MISSION_REQUEST_INT for each item, then MISSION_ACK."""

    def __init__(self, mission_type: int, timing: Timing = Timing()) -> None:
        super().__init__(mission_type, timing)
        self.count: int | None = None
        self.items: list[MissionItem] = []

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [RequestList(self.mission_type)])

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done or getattr(msg, "mission_type", None) != self.mission_type and not isinstance(msg, ItemInt):
            return []
        if isinstance(msg, Count) and self.count is None:
            self.count, self.opaque_id = msg.count, msg.opaque_id
            if msg.count == 0:
                self.done = True
                return [Ack(Result.ACCEPTED, self.mission_type)]
            return self._arm(now, [Request(0, self.mission_type)])
        if isinstance(msg, ItemInt) and msg.item.mission_type == self.mission_type and self.count is not None:
            if msg.item.seq != len(self.items):
                return []  # a duplicate or a stray: the current request stands
            self.items.append(msg.item)
            if len(self.items) == self.count:
                self.done = True
                return [Ack(Result.ACCEPTED, self.mission_type)]
            return self._arm(now, [Request(len(self.items), self.mission_type)])
        if isinstance(msg, Ack) and msg.result != Result.ACCEPTED:
            self._fail(self._rejected(msg, None, f"{TYPE_NAMES[self.mission_type]} download"))
        return []


class Clear(_Transfer):
    """MISSION_CLEAR_ALL until MISSION_ACK."""

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [ClearAll(self.mission_type)])

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done or not isinstance(msg, Ack) or msg.mission_type != self.mission_type:
            return []
        if msg.result == Result.ACCEPTED:
            self.done = True
        else:
            self._fail(self._rejected(msg, None, f"{TYPE_NAMES[self.mission_type]} clear"))
        return []
