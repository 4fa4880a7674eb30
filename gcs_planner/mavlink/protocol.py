"""The ground station's side of the MAVLink mission protocol, without I/O.

Each transfer is a state machine: feed it the messages that arrive (``receive``) and the clock
(``tick``); it returns the messages to send, and ``done`` / ``error`` say how it ended. Timeouts and
retries are constructor arguments (the protocol's defaults: 1.5 s, 5 retries). Requests that arrive
out of order or twice are answered; unrelated messages are ignored.

ArduPilot's and PX4's answers to lost and duplicated messages (libraries/GCS_MAVLink/
MissionItemProtocol.cpp, src/modules/mavlink/mavlink_mission.cpp) are read as the protocol means
them: an INVALID_SEQUENCE for a duplicated item does not end ArduPilot's transfer (it asks again), an
error answering a resent final item says nothing about the upload (``uncertain``: the read-back
decides), a DENIED once the vehicle has asked for our items answers a message of ours from outside
the transfer (ArduPilot's answer to a late read-back request: the upload goes on), and ERROR /
DENIED / OPERATION_CANCELLED end only this attempt (``retriable``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import LinkTimeout, MissionRejected
from ..mission.items import MissionItem, MissionType
from .messages import RESULT_TEXT, Ack, ClearAll, Count, ItemInt, Message, MissionResult, Request, RequestList

__all__ = ["Timing", "Upload", "Download", "Clear", "TYPE_NAMES", "RETRIABLE", "command_name", "type_name"]

TYPE_NAMES: dict[int, str] = {MissionType.MISSION: "mission", MissionType.FENCE: "fence", MissionType.RALLY: "rally"}

# Answers that end one attempt but say nothing against the next (the vehicle was busy, timed out, or
# saw a duplicate): a clean new attempt may succeed. Every other refusal is about the items.
RETRIABLE = frozenset(
    {
        MissionResult.ERROR,
        MissionResult.DENIED,
        MissionResult.OPERATION_CANCELLED,
        MissionResult.INVALID_SEQUENCE,
    }
)


def type_name(mission_type: int) -> str:
    return TYPE_NAMES.get(mission_type, f"mission type {mission_type}")


def command_name(command: int) -> str:
    """``MAV_CMD_NAV_WAYPOINT (16)``, from the dialect; the number alone when it does not know it."""
    from pymavlink.dialects.v20 import ardupilotmega as dialect

    entry = dialect.enums["MAV_CMD"].get(command)
    return f"{entry.name} ({command})" if entry is not None else f"command {command}"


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
    retriable: bool = False  # the error ends this attempt only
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

    @property
    def what(self) -> str:
        return f"{type_name(self.mission_type)} {type(self).__name__.lower()}"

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
                    f"{self.what}: no answer after {self.timing.retries} retries of {self.timing.timeout_s:g} s"
                ),
                retriable=True,
            )
            return []
        self.tries += 1
        self.deadline = now + self.timing.timeout_s
        return list(self.resend)

    def _fail(self, exc: Exception, retriable: bool = False) -> None:
        self.done, self.error, self.retriable = True, exc, retriable

    def _rejected(self, ack: Ack, about: str = "", capacity: int | None = None) -> MissionRejected:
        """The refusal as an error whose text says what was refused: the mission type itself (an
        answer before any item), or the item ``about`` names."""
        code = ack.result
        text = RESULT_TEXT.get(code, f"result {code}")  # type: ignore[call-overload]
        if code == MissionResult.NO_SPACE and capacity is not None:
            text = f"no space: the vehicle takes {capacity} {type_name(self.mission_type)} items"
        elif code == MissionResult.UNSUPPORTED and not about:
            text = f"the vehicle does not support {type_name(self.mission_type)} transfers"
        where = f" at {about}" if about else ""
        message = f"{self.what} rejected{where}: {text} (MISSION_ACK {code})"
        return MissionRejected(message, code, self.mission_type, capacity)

    def cancel(self, now: float) -> list[Message]:
        """Stop, telling the peer."""
        if self.done:
            return []
        self._fail(MissionRejected(f"{self.what} cancelled", MissionResult.OPERATION_CANCELLED, self.mission_type))
        return [Ack(MissionResult.OPERATION_CANCELLED, self.mission_type)]


class Upload(_Transfer):
    """MISSION_COUNT, then answer every MISSION_REQUEST(_INT) with its item, until MISSION_ACK.

    ``capacity_hint`` is read from the vehicle's STATUSTEXT (ArduPilot: "Only N items are
    supported") by the caller and reported with a NO_SPACE refusal. ``as_float`` answers with the
    legacy MISSION_ITEM (for a vehicle without MAV_PROTOCOL_CAPABILITY_MISSION_INT).

    When it ends, ``uncertain`` says the vehicle's answers do not tell whether it took the items (its
    final ack went missing, or a resent final item got an error): only a read-back can tell.
    ``confirmed`` is how many leading items the vehicle is known to have taken (it asked for the next).
    """

    def __init__(
        self, items: list[MissionItem], mission_type: int, timing: Timing = Timing(), *, as_float: bool = False
    ) -> None:
        super().__init__(mission_type, timing)
        self.items = list(items)
        self.as_float = as_float
        self.requested: set[int] = set()
        self.last_sent: int | None = None
        self.confirmed = 0
        self.capacity_hint: int | None = None
        self.uncertain = False

    @property
    def final_sent(self) -> bool:
        return bool(self.items) and (len(self.items) - 1) in self.requested

    @property
    def final_ack_lost(self) -> bool:
        return self.uncertain

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [Count(len(self.items), self.mission_type)])

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done or getattr(msg, "mission_type", None) != self.mission_type:
            return []
        if isinstance(msg, Request):
            if not 0 <= msg.seq < len(self.items):
                return []  # a request for an item we do not have: the vehicle is confused, wait for its ack
            self.requested.add(msg.seq)
            self.confirmed = max(self.confirmed, msg.seq)
            self.last_sent = msg.seq
            return self._arm(now, [ItemInt(self.items[msg.seq], self.as_float)])
        if isinstance(msg, Ack):
            self._on_ack(msg)
        return []

    def _on_ack(self, ack: Ack) -> None:
        if ack.result == MissionResult.ACCEPTED:
            if len(self.requested) < len(self.items):
                self._fail(
                    MissionRejected(
                        f"{self.what}: the vehicle accepted after requesting only "
                        f"{len(self.requested)} of {len(self.items)} items",
                        MissionResult.ERROR,
                        self.mission_type,
                    ),
                    retriable=True,
                )
                return
            self.done, self.opaque_id, self.confirmed = True, ack.opaque_id, len(self.items)
            return
        if ack.result == MissionResult.INVALID_SEQUENCE:
            return  # ArduPilot's answer to a duplicated item: its transfer goes on, it will ask again
        if ack.result == MissionResult.DENIED and self.requested and not self.final_sent:
            # the vehicle is taking our items, so the transfer it is busy with is ours: ArduPilot
            # answers DENIED to a message of ours from outside it (a read-back request of an attempt
            # before, late on a slow link) and goes on asking for the next item
            return
        last = self.last_sent
        about = "" if last is None else f"item {last} ({command_name(self.items[last].command)})"
        if self.final_sent and ack.result in RETRIABLE:
            # ArduPilot answers ERROR to a resent final item once its transfer is over (our copy of its
            # ACCEPTED was lost); PX4 answers ACCEPTED again. Either way the read-back decides.
            self.uncertain = True
            self._fail(self._rejected(ack, about), retriable=True)
            return
        if ack.result in RETRIABLE:
            self._fail(self._rejected(ack), retriable=True)
            return
        self._fail(self._rejected(ack, about, self.capacity_hint))

    def tick(self, now: float) -> list[Message]:
        """On timeout resend MISSION_COUNT (nothing requested yet) or the final item (its ack is
        missing); in between, the vehicle drives the transfer by asking again: an item it did not
        ask for would be taken as the next one by some autopilots (MAVSDK's server appends every
        item it receives), so none is resent unasked. Each timeout still counts as a retry."""
        in_between = bool(self.requested) and not self.final_sent
        if in_between and not self.done and now >= self.deadline:
            saved, self.resend = self.resend, []
            out = super().tick(now)
            self.resend = saved
        else:
            out = super().tick(now)
        if self.done and isinstance(self.error, LinkTimeout) and self.final_sent:
            self.uncertain = True  # every item went out; only the vehicle's ack is missing
        return out


class Download(_Transfer):
    """MISSION_REQUEST_LIST, MISSION_COUNT, then MISSION_REQUEST_INT (``legacy``: MISSION_REQUEST)
    for each item, then MISSION_ACK. Items may come back as MISSION_ITEM_INT or MISSION_ITEM."""

    def __init__(self, mission_type: int, timing: Timing = Timing(), *, legacy: bool = False) -> None:
        super().__init__(mission_type, timing)
        self.legacy = legacy
        self.count: int | None = None
        self.items: list[MissionItem] = []
        self.as_float = False  # some item came as the float MISSION_ITEM

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [RequestList(self.mission_type)])

    def _request(self, seq: int) -> Request:
        return Request(seq, self.mission_type, self.legacy)

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done:
            return []
        if isinstance(msg, ItemInt):
            if msg.item.mission_type != self.mission_type or self.count is None:
                return []
            if msg.item.seq != len(self.items):
                return []  # a duplicate or a stray: the current request stands
            self.items.append(msg.item)
            self.as_float = self.as_float or msg.as_float
            if len(self.items) == self.count:
                self.done = True
                return [Ack(MissionResult.ACCEPTED, self.mission_type)]
            return self._arm(now, [self._request(len(self.items))])
        if getattr(msg, "mission_type", None) != self.mission_type:
            return []
        if isinstance(msg, Count) and self.count is None:
            self.count, self.opaque_id = msg.count, msg.opaque_id
            if msg.count == 0:
                self.done = True
                return [Ack(MissionResult.ACCEPTED, self.mission_type)]
            return self._arm(now, [self._request(0)])
        if isinstance(msg, Ack) and msg.result != MissionResult.ACCEPTED:
            about = "" if self.count is None else f"item {len(self.items)}"
            self._fail(self._rejected(msg, about), retriable=msg.result in RETRIABLE)
        return []


class Clear(_Transfer):
    """MISSION_CLEAR_ALL until MISSION_ACK."""

    def start(self, now: float) -> list[Message]:
        return self._arm(now, [ClearAll(self.mission_type)])

    def receive(self, msg: Message, now: float) -> list[Message]:
        if self.done or not isinstance(msg, Ack) or msg.mission_type != self.mission_type:
            return []
        if msg.result == MissionResult.ACCEPTED:
            self.done = True
        else:
            self._fail(self._rejected(msg), retriable=msg.result in RETRIABLE)
        return []
