"""Talking to one vehicle over any transport: who it is, what it can do, and driving a transfer.

The transport (a real ``Link`` or the fake-clock ``sim.loopback.Loopback``) brings clock and I/O;
everything here is the same code for both, so the recovery paths run on the fake clock in tests.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from ..errors import LinkError, LinkTimeout, MissionRejected, VehicleStateError
from ..mission.profiles import AUTOPILOT_NAMES
from .messages import (
    Ack,
    Autopilot,
    AutopilotVersion,
    Capability,
    ClearAll,
    CommandAck,
    CommandLong,
    Count,
    Heartbeat,
    ItemInt,
    MavType,
    Message,
    MissionResult,
    Received,
    Request,
    RequestList,
    StatusText,
)
from .protocol import TYPE_NAMES, Download, Upload, _Transfer

__all__ = [
    "Transport",
    "Vehicle",
    "Progress",
    "is_vehicle",
    "find_vehicle",
    "query_capabilities",
    "run_transfer",
    "send_command",
]

Progress = Callable[[str, int, int], None]  # (mission type, done, total)
_ONLY_N = re.compile(r"only (\d+) items", re.IGNORECASE)
MAV_CMD_REQUEST_MESSAGE, MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, AUTOPILOT_VERSION_ID = 512, 520, 148
MAV_RESULT_ACCEPTED = 0
_MISSION_MESSAGES = (Count, Request, ItemInt, Ack, RequestList, ClearAll)
AUTOPILOT_COMPONENT = 1  # MAV_COMP_ID_AUTOPILOT1


class Transport(Protocol):
    """What the session needs of a link: our ids, send, receive with a timeout, and a clock."""

    us: tuple[int, int]

    def send(self, msg: Message, target: tuple[int, int], mavlink1: bool = False) -> None: ...

    def receive(self, timeout_s: float) -> Received | None: ...

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


@dataclass(frozen=True, slots=True)
class Vehicle:
    """The autopilot found by discovery; ``mavlink1``: its heartbeat came as MAVLink 1."""

    system: int
    component: int
    autopilot: int  # MAV_AUTOPILOT: 3 ArduPilot, 12 PX4, 0 generic
    vehicle_type: int
    mavlink1: bool = False

    @property
    def target(self) -> tuple[int, int]:
        return self.system, self.component

    @property
    def kind(self) -> str:
        return AUTOPILOT_NAMES.get(self.autopilot, f"autopilot {self.autopilot}")


def is_vehicle(hb: Heartbeat) -> bool:
    """An autopilot's heartbeat, not a ground station's, companion computer's or peripheral's."""
    return hb.autopilot != Autopilot.INVALID and hb.vehicle_type not in MavType._value2member_map_


def _describe(src: tuple[int, int], hb: Heartbeat) -> str:
    kind = MavType(hb.vehicle_type).name if hb.vehicle_type in MavType._value2member_map_ else f"type {hb.vehicle_type}"
    return f"system {src[0]} component {src[1]} ({kind})"


def find_vehicle(
    link: Transport,
    wait_s: float,
    system: int | None = None,
    component: int | None = None,
    settle_s: float = 1.2,
) -> Vehicle:
    """The one autopilot on the link (or the one ``system``/``component`` names).

    Without ``system`` it listens ``settle_s`` past the first autopilot heartbeat (heartbeats come
    at 1 Hz) and refuses, listing them, when several systems answer: a mission for one field must
    not go to whichever vehicle spoke first. Heartbeats of non-vehicles are ignored.
    """
    start = link.now()
    end = start + wait_s
    found: dict[tuple[int, int], tuple[Heartbeat, bool]] = {}
    others: dict[tuple[int, int], Heartbeat] = {}
    first_at: float | None = None
    while link.now() < end and (first_at is None or link.now() < first_at + settle_s):
        rx = link.receive(min(0.2, max(0.0, end - link.now())))
        if rx is None or not isinstance(rx.msg, Heartbeat):
            continue
        if not is_vehicle(rx.msg):
            others[rx.src] = rx.msg
            continue
        if (system is not None and rx.src[0] != system) or (component is not None and rx.src[1] != component):
            continue
        found.setdefault(rx.src, (rx.msg, rx.mavlink1))
        if system is not None:
            break  # the one asked for
        first_at = first_at if first_at is not None else link.now()
    if not found:
        who = (
            ""
            if system is None
            else f" (system {system}" + ("" if component is None else f", component {component}") + ")"
        )
        heard = f"; heard only {', '.join(_describe(s, h) for s, h in sorted(others.items()))}" if others else ""
        raise LinkError(f"no autopilot heartbeat within {wait_s:g} s{who}{heard}")
    systems = sorted({s for s, _ in found})
    if len(systems) > 1:
        listed = ", ".join(f"system {k[0]} ({AUTOPILOT_NAMES.get(found[k][0].autopilot, '?')})" for k in sorted(found))
        raise VehicleStateError(f"several vehicles answer on this link: {listed}; choose one with --target-system")
    src = min(found, key=lambda k: (k[1] != AUTOPILOT_COMPONENT, k[1]))
    hb, v1 = found[src]
    return Vehicle(src[0], src[1], hb.autopilot, hb.vehicle_type, v1)


def send_command(
    link: Transport, vehicle: Vehicle, command: int, *params: float, timeout_s: float = 3.0, resend_s: float = 1.0
) -> None:
    """COMMAND_LONG until its COMMAND_ACK (resent every ``resend_s``); raise on refusal or silence."""
    from ..errors import CommandRefused

    p = tuple(float(v) for v in params) + (0.0,) * (7 - len(params))
    msg = CommandLong(command, p)  # type: ignore[arg-type]
    end = link.now() + timeout_s
    next_send = link.now()
    while link.now() < end:
        if link.now() >= next_send:
            link.send(msg, vehicle.target, vehicle.mavlink1)
            next_send = link.now() + resend_s
        rx = link.receive(min(0.1, max(0.0, end - link.now())))
        if rx is not None and rx.for_us(vehicle.target, link.us) and isinstance(rx.msg, CommandAck):
            if rx.msg.command == command:
                if rx.msg.result != MAV_RESULT_ACCEPTED:
                    raise CommandRefused(
                        f"command {command} refused (MAV_RESULT {rx.msg.result})", command, rx.msg.result
                    )
                return
    raise LinkTimeout(f"command {command}: no COMMAND_ACK within {timeout_s:g} s")


def query_capabilities(link: Transport, vehicle: Vehicle, timeout_s: float = 1.0, tries: int = 3) -> int | None:
    """The vehicle's MAV_PROTOCOL_CAPABILITY bits from AUTOPILOT_VERSION, asked for with
    MAV_CMD_REQUEST_MESSAGE (and the older REQUEST_AUTOPILOT_CAPABILITIES); None when it never says."""
    asks = [
        CommandLong(MAV_CMD_REQUEST_MESSAGE, (float(AUTOPILOT_VERSION_ID),) + (0.0,) * 6),
        CommandLong(MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1.0,) + (0.0,) * 6),
    ]
    for k in range(tries):
        link.send(asks[k % 2], vehicle.target, vehicle.mavlink1)
        end = link.now() + timeout_s
        while link.now() < end:
            rx = link.receive(min(0.1, max(0.0, end - link.now())))
            if rx is not None and rx.for_us(vehicle.target, link.us) and isinstance(rx.msg, AutopilotVersion):
                return rx.msg.capabilities
    return None


def has(capabilities: int | None, bit: Capability) -> bool | None:
    """Whether the bit is set; None when the capabilities are unknown."""
    return None if capabilities is None else bool(capabilities & bit)


def run_transfer(link: Transport, machine: _Transfer, vehicle: Vehicle, progress: Progress | None = None) -> None:
    """Drive a protocol state machine over ``link`` until it is done; raise its error.

    Only messages from the vehicle's system *and* component, addressed to us (or to everyone), are
    fed to the machine: another ground station's or a companion computer's traffic is not an answer.
    """
    for m in machine.start(link.now()):
        link.send(m, vehicle.target, vehicle.mavlink1)
    total = len(machine.items) if isinstance(machine, Upload) else 0
    while not machine.done:
        rx = link.receive(max(0.0, min(0.05, machine.deadline - link.now())))
        now = link.now()
        out: list[Message] = []
        if rx is not None and rx.for_us(vehicle.target, link.us):
            if isinstance(rx.msg, StatusText):
                _capacity_from(rx.msg, machine)
            elif isinstance(rx.msg, _MISSION_MESSAGES):
                out = machine.receive(rx.msg, now)
        out += machine.tick(now)
        for m in out:
            link.send(m, vehicle.target, vehicle.mavlink1)
        if progress is not None:
            if isinstance(machine, Upload):
                progress(TYPE_NAMES[machine.mission_type], len(machine.requested), total)
            elif isinstance(machine, Download) and machine.count:
                progress(TYPE_NAMES[machine.mission_type], len(machine.items), machine.count)
    err = machine.error
    if isinstance(machine, Upload) and isinstance(err, MissionRejected) and err.ack_code == MissionResult.NO_SPACE:
        end = link.now() + 0.3  # the explaining STATUSTEXT may trail the ack: listen a moment
        while link.now() < end and machine.capacity_hint is None:
            rx = link.receive(0.05)
            if rx is not None and rx.src == vehicle.target and isinstance(rx.msg, StatusText):
                _capacity_from(rx.msg, machine)
        err = machine._rejected(Ack(MissionResult.NO_SPACE, machine.mission_type), "", machine.capacity_hint)
    if err is not None:
        raise err


def _capacity_from(text: StatusText, machine: _Transfer) -> None:
    found = _ONLY_N.search(text.text)
    if found and isinstance(machine, Upload):
        machine.capacity_hint = int(found.group(1))
