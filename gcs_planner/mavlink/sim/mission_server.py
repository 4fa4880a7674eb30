"""The autopilot's side of the mission protocol, without I/O, with ArduPilot's and PX4's habits."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ...mission.items import Frame, MissionItem
from ...mission.profiles import AutopilotProfile
from ..messages import Ack, ClearAll, Count, ItemInt, Message, Request, RequestList, Result

__all__ = ["MissionServer"]


@dataclass
class _Receiving:
    count: int
    items: list[MissionItem] = field(default_factory=list)
    deadline: float = 0.0
    tries: int = 0


class MissionServer:
    """Mission, fence and rally storage with the server side of upload, download and clear.

    ArduPilot habits (as seen on ArduCopter 4.7 SITL): it asks for items with the legacy
    MISSION_REQUEST, refuses uploads with NO_SPACE ("Only 0 items are supported") until
    ``ready_at``, keeps its own home as mission item 0, and reads back frame 6 as 3 and items
    without a position in frame 0. An upload is committed only when complete: a failed one leaves
    the previous mission as it was. ``statustext`` collects the texts to send.
    """

    def __init__(
        self,
        profile: AutopilotProfile,
        home: MissionItem,
        capacities: dict[int, int],
        *,
        ready_at: float = 0.0,
        timeout_s: float = 1.5,
        retries: int = 5,
    ) -> None:
        self.profile = profile
        self.home = home
        self.capacities = capacities
        self.ready_at = ready_at
        self.timeout_s = timeout_s
        self.retries = retries
        self.stored: dict[int, list[MissionItem]] = {0: [home] if profile.home_at_seq0 else [], 1: [], 2: []}
        self._rx: dict[int, _Receiving] = {}
        self.statustext: list[str] = []
        self.changed = 0  # bumps whenever a stored list changes

    def _request(self, seq: int, mission_type: int) -> Request:
        return Request(seq, mission_type, legacy=self.profile.home_at_seq0)

    def _readback(self, it: MissionItem) -> MissionItem:
        if not self.profile.home_at_seq0:
            return it
        if it.frame == Frame.GLOBAL_RELATIVE_ALT_INT:
            it = replace(it, frame=Frame.GLOBAL_RELATIVE_ALT)
        if not it.has_position and it.frame == Frame.MISSION:
            it = replace(it, frame=Frame.GLOBAL)
        return it

    def abort(self) -> None:
        """Drop unfinished uploads (a reboot)."""
        self._rx.clear()

    def receive(self, msg: Message, now: float) -> list[Message]:
        if isinstance(msg, Count):
            t = msg.mission_type
            cap = 0 if now < self.ready_at else self.capacities.get(t, 0)
            if msg.count > cap:
                self.statustext.append(f"Only {cap} items are supported")
                return [Ack(Result.NO_SPACE, t)]
            if msg.count == 0:
                self._commit(t, [])
                return [Ack(Result.ACCEPTED, t)]
            self._rx[t] = _Receiving(msg.count, deadline=now + self.timeout_s)
            return [self._request(0, t)]
        if isinstance(msg, ItemInt):
            t = msg.item.mission_type
            rx = self._rx.get(t)
            if rx is None:
                stored = self.stored.get(t, [])
                if stored and msg.item.seq == len(stored) - 1:
                    return [Ack(Result.ACCEPTED, t)]  # the final item again: our ack was lost
                return []
            if msg.item.seq < len(rx.items):
                return []  # a duplicate of an item we have
            if msg.item.seq > len(rx.items):
                return [self._request(len(rx.items), t)]  # ask again for the item we need
            rx.items.append(msg.item)
            rx.deadline, rx.tries = now + self.timeout_s, 0
            if len(rx.items) < rx.count:
                return [self._request(len(rx.items), t)]
            del self._rx[t]
            self._commit(t, rx.items)
            return [Ack(Result.ACCEPTED, t)]
        if isinstance(msg, RequestList):
            return [Count(len(self.stored[msg.mission_type]), msg.mission_type)]
        if isinstance(msg, Request):
            items = self.stored.get(msg.mission_type, [])
            if 0 <= msg.seq < len(items):
                return [ItemInt(self._readback(items[msg.seq]))]
            return [Ack(Result.INVALID_SEQUENCE, msg.mission_type)]
        if isinstance(msg, ClearAll):
            self._rx.pop(msg.mission_type, None)
            self._commit(msg.mission_type, [])
            return [Ack(Result.ACCEPTED, msg.mission_type)]
        if isinstance(msg, Ack) and msg.result == Result.OPERATION_CANCELLED:
            self._rx.pop(msg.mission_type, None)
        return []

    def _commit(self, mission_type: int, items: list[MissionItem]) -> None:
        if mission_type == 0 and self.profile.home_at_seq0:
            items = [self.home] + [replace(i, target_system=0, target_component=0) for i in items[1:]]
        self.stored[mission_type] = [replace(i, target_system=0, target_component=0, current=0) for i in items]
        self.changed += 1

    def tick(self, now: float) -> list[Message]:
        out: list[Message] = []
        for t, rx in list(self._rx.items()):
            if now < rx.deadline:
                continue
            if rx.tries >= self.retries:
                del self._rx[t]  # give up; the previous mission stays
                out.append(Ack(Result.ERROR, t))
                continue
            rx.tries += 1
            rx.deadline = now + self.timeout_s
            out.append(self._request(len(rx.items), t))
        return out
