"""The simulated autopilot's MAVLink behaviour without I/O: addressing, heartbeat, capabilities, missions."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..messages import (
    Ack,
    Autopilot,
    AutopilotVersion,
    ClearAll,
    CommandAck,
    CommandLong,
    Count,
    Heartbeat,
    Inbound,
    ItemInt,
    Received,
    Request,
    RequestList,
    StatusText,
)
from .mission_server import MissionServer

__all__ = ["VehicleCore", "Outgoing", "strip_to_mavlink1"]

MAV_TYPE_QUADROTOR = 2
MAV_CMD_REQUEST_MESSAGE, MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, AUTOPILOT_VERSION_ID = 512, 520, 148
MAV_RESULT_ACCEPTED, MAV_RESULT_UNSUPPORTED = 0, 3


@dataclass(frozen=True, slots=True)
class Outgoing:
    """A message the vehicle sends, and to whom (None: no target fields)."""

    msg: Inbound
    target: tuple[int, int] | None


def strip_to_mavlink1(msg: Inbound) -> Inbound:
    """The message as MAVLink 1 carries it: without extension fields (mission_type reads as 0)."""
    if isinstance(msg, Count | Request | Ack | RequestList | ClearAll):
        return replace(msg, mission_type=0)
    if isinstance(msg, ItemInt):
        return replace(msg, item=replace(msg.item, mission_type=0))
    return msg


class VehicleCore:
    """One simulated autopilot: answers messages addressed to it (or broadcast) and ignores the
    rest, replies to whoever asked, announces itself, and reports its capabilities.

    ``mavlink1``: None, "port" (it sends MAVLink 1, reads both: ArduPilot on a MAVLink 1 serial
    port) or "only" (it cannot read MAVLink 2 at all).
    """

    def __init__(
        self,
        server: MissionServer,
        system: int = 1,
        component: int = 1,
        *,
        autopilot: int | None = None,
        vehicle_type: int = MAV_TYPE_QUADROTOR,
        mavlink1: str | None = None,
    ) -> None:
        self.server = server
        self.id = (system, component)
        self.autopilot = autopilot if autopilot is not None else server.profile.autopilot_id
        self.vehicle_type = vehicle_type
        self.mavlink1 = mavlink1
        self.base_mode = 0
        self.custom_mode = 0

    def addressed_to_me(self, rx: Received) -> bool:
        if rx.target is None:
            return True
        ts, tc = rx.target
        return ts in (0, self.id[0]) and tc in (0, self.id[1])

    def heartbeat(self) -> Outgoing:
        return Outgoing(Heartbeat(self.vehicle_type, self.autopilot, self.base_mode, self.custom_mode), None)

    def receive(self, rx: Received, now: float) -> list[Outgoing]:
        """Answers to one incoming message (nothing for messages meant for someone else)."""
        if rx.src == self.id or not self.addressed_to_me(rx):
            return []
        if self.mavlink1 == "only" and not rx.mavlink1:
            return []
        msg = strip_to_mavlink1(rx.msg) if rx.mavlink1 else rx.msg
        if isinstance(msg, Heartbeat):
            return []
        if isinstance(msg, CommandLong):
            return self._command(msg, rx.src)
        answers = self.server.receive(msg, now, rx.src)  # type: ignore[arg-type]
        return self._texts() + [Outgoing(a, rx.src) for a in answers]

    def _command(self, msg: CommandLong, sender: tuple[int, int]) -> list[Outgoing]:
        caps = self.server.habits.capabilities
        asks_version = (msg.command == MAV_CMD_REQUEST_MESSAGE and int(msg.params[0]) == AUTOPILOT_VERSION_ID) or (
            msg.command == MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
        )
        if not asks_version:
            return []  # the runner answers the flight commands
        if caps is None:
            return [Outgoing(CommandAck(msg.command, MAV_RESULT_UNSUPPORTED), sender)]
        return [
            Outgoing(CommandAck(msg.command, MAV_RESULT_ACCEPTED), sender),
            Outgoing(AutopilotVersion(caps), None),
        ]

    def handles_command(self, msg: CommandLong) -> bool:
        return msg.command in (MAV_CMD_REQUEST_MESSAGE, MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES)

    def _texts(self) -> list[Outgoing]:
        out = [Outgoing(StatusText(t), None) for t in self.server.statustext]
        self.server.statustext.clear()
        return out

    def tick(self, now: float) -> list[Outgoing]:
        sent = self.server.tick(now)
        return self._texts() + [Outgoing(m, self.server.partner) for m in sent]


GENERIC_AUTOPILOT = Autopilot.GENERIC
