"""The autopilot's side of the mission protocol, without I/O, with ArduPilot's and PX4's habits."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ...mission.items import Cmd, Frame, MissionItem, MissionType, has_location
from ...mission.profiles import AutopilotProfile
from ..messages import (
    Ack,
    Capability,
    ClearAll,
    Count,
    ItemInt,
    Message,
    MissionResult,
    ParamRequestRead,
    ParamSet,
    ParamValue,
    Request,
    RequestList,
)
from ..params import stored
from ..readback import PX4_KEPT_PARAMS, ardupilot_stored

__all__ = ["Habits", "HABITS", "MissionServer"]

GCS = (255, 190)
# ArduCopter's AC_Sprayer parameters and defaults (libraries/AC_Sprayer): name, value, MAV_PARAM_TYPE
SPRAYER_PARAMS = (
    ("SPRAY_ENABLE", 0.0, 2),
    ("SPRAY_PUMP_RATE", 10.0, 9),
    ("SPRAY_SPINNER", 1300.0, 4),
    ("SPRAY_SPEED_MIN", 100.0, 9),
    ("SPRAY_PUMP_MIN", 0.0, 2),
)
_ALL_CAPS = Capability.MISSION_FLOAT | Capability.MISSION_INT | Capability.MISSION_FENCE | Capability.MISSION_RALLY


@dataclass(frozen=True, slots=True)
class Habits:
    """How one autopilot family runs the vehicle side of the mission protocol.

    ArduPilot (libraries/GCS_MAVLink/MissionItemProtocol.cpp): asks with the legacy MISSION_REQUEST,
    writes mission and rally items as they arrive after truncating at MISSION_COUNT (an aborted
    upload leaves part new, part old; the fence is committed at the end), answers an item out of
    sequence with INVALID_SEQUENCE and goes on, an item after the transfer with ERROR, a download or
    another sender's upload during a transfer with DENIED, and cancels after 8 s of silence.
    PX4 (src/modules/mavlink/mavlink_mission.cpp): asks in the mode the ground station uses, stores
    into the inactive copy and switches at the end, ignores items out of sequence, re-acks a resent
    final item, refuses commands its parser lacks with UNSUPPORTED, and drops the transfer silently
    after its timeout.
    """

    legacy_requests: bool
    stores_as_received: frozenset[int]  # mission types written item by item
    readback: str  # "ardupilot" | "px4" | "exact"
    wrong_seq_nack: bool
    resent_final_reack: bool
    other_sender_reply: int  # MISSION_ACK for another ground station during a transfer
    cancel_ack_on_timeout: bool
    refused_commands: frozenset[int] = frozenset()
    types: frozenset[int] = frozenset({MissionType.MISSION, MissionType.FENCE, MissionType.RALLY})  # kept
    ignores_mission_type: bool = False  # ArduPilot 3.x: every transfer is the mission
    capabilities: int | None = _ALL_CAPS  # None: it never answers AUTOPILOT_VERSION
    params: tuple[tuple[str, float, int], ...] = ()  # parameters it answers PARAM_* for


ARDUPILOT = Habits(
    legacy_requests=True,
    stores_as_received=frozenset({MissionType.MISSION, MissionType.RALLY}),
    readback="ardupilot",
    wrong_seq_nack=True,
    resent_final_reack=False,
    other_sender_reply=MissionResult.DENIED,
    cancel_ack_on_timeout=True,
    params=SPRAYER_PARAMS,
)
PX4 = Habits(
    legacy_requests=False,
    stores_as_received=frozenset(),
    readback="px4",
    wrong_seq_nack=False,
    resent_final_reack=True,
    other_sender_reply=MissionResult.ERROR,
    cancel_ack_on_timeout=False,
    refused_commands=frozenset({Cmd.DO_SET_SERVO, Cmd.DO_SET_RELAY, Cmd.DO_SPRAYER, Cmd.NAV_ARC_WAYPOINT}),
)
GENERIC = replace(PX4, readback="exact", refused_commands=frozenset(), capabilities=None)
HABITS = {"ardupilot": ARDUPILOT, "px4": PX4, "generic": GENERIC}

_TO_INT = {
    Frame.GLOBAL: Frame.GLOBAL_INT,
    Frame.GLOBAL_RELATIVE_ALT: Frame.GLOBAL_RELATIVE_ALT_INT,
    Frame.GLOBAL_TERRAIN_ALT: Frame.GLOBAL_TERRAIN_ALT_INT,  # ArduPilot reads 11 back as 10
}
_TO_FLOAT = {v: k for k, v in _TO_INT.items()}


@dataclass
class _Receiving:
    count: int
    partner: tuple[int, int]
    items: list[MissionItem] = field(default_factory=list)
    last_heard: float = 0.0
    last_request: float = 0.0


class MissionServer:
    """Mission, fence and rally storage with the server side of upload, download and clear.

    Common to both (as seen on ArduCopter 4.7 SITL for ArduPilot): NO_SPACE ("Only N items are
    supported") until ``ready_at``, ArduPilot's own home as mission item 0, its read-back of frame 6
    as 3 and of items without a position in frame 0; PX4's read-back in INT mode of frame 3 as 6 and
    0 as 5, keeping only the params it stores. ``statustext`` collects the texts to send; replies
    from ``receive`` go to the sender, those from ``tick`` to ``partner``.
    """

    def __init__(
        self,
        profile: AutopilotProfile,
        home: MissionItem,
        capacities: dict[int, int],
        *,
        habits: Habits | None = None,
        ready_at: float = 0.0,
        timeout_s: float = 1.5,
        retries: int = 5,
    ) -> None:
        self.profile = profile
        self.habits = habits or HABITS.get(profile.name, GENERIC)
        self.home = home
        self.capacities = capacities
        self.ready_at = ready_at
        self.timeout_s = timeout_s  # between repeated requests
        self.give_up_s = timeout_s * (retries + 1)  # silence that ends a transfer (ArduPilot: 8 s)
        self.stored: dict[int, list[MissionItem]] = {0: [home] if profile.home_at_seq0 else [], 1: [], 2: []}
        self._rx: dict[int, _Receiving] = {}
        self._last_done: dict[int, tuple[tuple[int, int], int]] = {}  # type -> (partner, count) of the last upload
        self.statustext: list[str] = []
        self.partner = GCS
        self.changed = 0  # bumps whenever a stored list changes
        self.params = {name: (value, kind) for name, value, kind in self.habits.params}
        self.read_only: set[str] = set()  # writes to these are refused (the old value is answered)

    # -- helpers ----------------------------------------------------------------------------------
    def _type(self, mission_type: int) -> int:
        return MissionType.MISSION if self.habits.ignores_mission_type else mission_type

    def _ack(self, result: int, mission_type: int) -> Ack:
        return Ack(result, 0 if self.habits.ignores_mission_type else mission_type)

    def _request(self, seq: int, mission_type: int) -> Request:
        return Request(seq, 0 if self.habits.ignores_mission_type else mission_type, legacy=self.habits.legacy_requests)

    def _readback(self, it: MissionItem, int_mode: bool) -> MissionItem:
        h = self.habits.readback
        located = has_location(it.command)
        if h == "ardupilot":
            frame = _TO_FLOAT.get(it.frame, it.frame)  # type: ignore[call-overload]
            if not located and frame == Frame.MISSION:
                frame = Frame.GLOBAL
            if it.mission_type == MissionType.MISSION:
                it = ardupilot_stored(it)
            return replace(it, frame=frame)
        if h == "px4":
            frame = it.frame
            if located:
                frame = int((_TO_INT if int_mode else _TO_FLOAT).get(Frame(it.frame), it.frame))
            kept = PX4_KEPT_PARAMS.get(it.command)
            if kept is None:
                return replace(it, frame=frame)
            params = {f"param{k}": (getattr(it, f"param{k}") if k in kept else 0.0) for k in (1, 2, 3, 4)}
            if 4 in kept and not math.isnan(params["param4"]):
                params["param4"] = params["param4"] % 360.0
            return replace(
                it,
                frame=frame,
                param1=params["param1"],
                param2=params["param2"],
                param3=params["param3"],
                param4=params["param4"],
            )
        return it

    def abort(self) -> None:
        """Drop unfinished uploads (a reboot)."""
        self._rx.clear()

    def _busy_with_other(self, sender: tuple[int, int]) -> bool:
        return any(rx.partner != sender for rx in self._rx.values())

    # -- messages ---------------------------------------------------------------------------------
    def _param(self, msg: ParamSet | ParamRequestRead) -> list[Message]:
        """ArduPilot's parameter answers: a PARAM_VALUE for a known name, silence for an unknown or
        hidden one (a group's parameters are hidden while its ``*_ENABLE`` is 0)."""
        group, _, _ = msg.name.partition("_")
        enable = self.params.get(f"{group}_ENABLE")
        if msg.name not in self.params or (enable is not None and enable[0] == 0 and msg.name != f"{group}_ENABLE"):
            return []
        value, kind = self.params[msg.name]
        if isinstance(msg, ParamSet) and msg.name not in self.read_only:
            value = stored(msg.value, kind)
            self.params[msg.name] = (value, kind)
        names = list(self.params)
        return [ParamValue(msg.name, value, kind, len(names), names.index(msg.name))]

    def receive(self, msg: Message, now: float, sender: tuple[int, int] = GCS) -> list[Message]:
        if isinstance(msg, ParamSet | ParamRequestRead):
            return self._param(msg)
        mt = getattr(msg, "mission_type", None)
        if isinstance(msg, ItemInt):
            mt = msg.item.mission_type
        if mt is None:
            return []
        t = self._type(mt)
        if t not in self.habits.types:
            return [self._ack(MissionResult.UNSUPPORTED, mt)]
        if isinstance(msg, Count):
            return self._count(msg, t, now, sender)
        if isinstance(msg, ItemInt):
            return self._item(msg.item, t, now, sender)
        if isinstance(msg, RequestList | Request):
            if t in self._rx:  # ArduPilot: DENIED; PX4: busy, the request is dropped
                return [self._ack(MissionResult.DENIED, mt)] if self.habits.wrong_seq_nack else []
            if isinstance(msg, RequestList):
                return [Count(len(self.stored[t]), mt)]
            items = self.stored.get(t, [])
            if 0 <= msg.seq < len(items):
                got = self._readback(items[msg.seq], int_mode=not msg.legacy)
                return [ItemInt(replace(got, mission_type=mt), as_float=msg.legacy)]
            return [self._ack(MissionResult.INVALID_SEQUENCE, mt)]
        if isinstance(msg, ClearAll):
            if t in self._rx:
                return [self._ack(MissionResult.ERROR, mt)] if self.habits.wrong_seq_nack else []
            self._commit(t, [])
            return [self._ack(MissionResult.ACCEPTED, mt)]
        if isinstance(msg, Ack) and msg.result == MissionResult.OPERATION_CANCELLED:
            rx = self._rx.get(t)
            if rx is not None and rx.partner == sender:
                del self._rx[t]
        return []

    def _count(self, msg: Count, t: int, now: float, sender: tuple[int, int]) -> list[Message]:
        rx = self._rx.get(t)
        if rx is not None:
            if rx.partner != sender:
                return [self._ack(self.habits.other_sender_reply, msg.mission_type)]
            if not self.habits.wrong_seq_nack and rx.items:  # PX4: busy mid-transfer
                self.statustext.append("WPM: REJ. CMD: Busy")
                return [self._ack(MissionResult.ERROR, msg.mission_type)]
            del self._rx[t]  # ArduPilot lets the same sender restart
        cap = 0 if now < self.ready_at else self.capacities.get(t, 0)
        if msg.count > cap:
            self.statustext.append(f"Only {cap} items are supported")
            return [self._ack(MissionResult.NO_SPACE, msg.mission_type)]
        if t in self.habits.stores_as_received:
            keep = self.stored[t][: max(msg.count, 1 if self._has_home(t) else 0)]
            if keep != self.stored[t]:
                self.stored[t] = keep
                self.changed += 1
        if msg.count == 0:
            self._commit(t, [])
            self._last_done[t] = (sender, 0)
            return [self._ack(MissionResult.ACCEPTED, msg.mission_type)]
        self._rx[t] = _Receiving(msg.count, sender, last_heard=now, last_request=now)
        self.partner = sender
        return [self._request(0, t)]

    def _has_home(self, t: int) -> bool:
        return t == MissionType.MISSION and self.profile.home_at_seq0

    def _item(self, it: MissionItem, t: int, now: float, sender: tuple[int, int]) -> list[Message]:
        mt = it.mission_type
        rx = self._rx.get(t)
        if rx is None:
            done = self._last_done.get(t)
            if self.habits.resent_final_reack and done is not None and done[0] == sender and it.seq == done[1] - 1:
                return [self._ack(MissionResult.ACCEPTED, mt)]  # PX4: the final item again, our ack was lost
            return [self._ack(MissionResult.ERROR, mt)]
        if rx.partner != sender:
            return [self._ack(self.habits.other_sender_reply, mt)]
        if it.seq != len(rx.items):
            return [self._ack(MissionResult.INVALID_SEQUENCE, mt)] if self.habits.wrong_seq_nack else []
        if it.command in self.habits.refused_commands:
            del self._rx[t]
            return [self._ack(MissionResult.UNSUPPORTED, mt)]
        rx.items.append(it)
        rx.last_heard = rx.last_request = now
        if t in self.habits.stores_as_received:
            self._store_one(t, it)
        if len(rx.items) < rx.count:
            return [self._request(len(rx.items), t)]
        del self._rx[t]
        self._commit(t, rx.items)
        self._last_done[t] = (sender, rx.count)
        return [self._ack(MissionResult.ACCEPTED, mt)]

    def _clean(self, it: MissionItem, t: int) -> MissionItem:
        return replace(it, target_system=0, target_component=0, current=0, mission_type=t)

    def _store_one(self, t: int, it: MissionItem) -> None:
        items = self.stored[t]
        if self._has_home(t) and it.seq == 0:
            return  # ArduPilot keeps its own home as item 0
        if it.seq < len(items):
            items[it.seq] = self._clean(it, t)
        else:
            items.append(self._clean(it, t))
        self.changed += 1

    def _commit(self, t: int, items: list[MissionItem]) -> None:
        if self._has_home(t):
            items = [self.home] + list(items[1:])
        self.stored[t] = [self._clean(i, t) for i in items]
        self.changed += 1

    def tick(self, now: float) -> list[Message]:
        out: list[Message] = []
        for t, rx in list(self._rx.items()):
            if now - rx.last_heard > self.give_up_s:
                del self._rx[t]  # give up; what was stored item by item stays
                if self.habits.cancel_ack_on_timeout:
                    self.partner = rx.partner
                    out.append(self._ack(MissionResult.OPERATION_CANCELLED, t))
                else:
                    self.statustext.append("Operation timeout")
                continue
            if now - rx.last_request >= self.timeout_s:
                rx.last_request = now
                self.partner = rx.partner
                out.append(self._request(len(rx.items), t))
        return out
