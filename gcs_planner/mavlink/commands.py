"""Flying a mission: arm, AUTO mode, MISSION_START, and following it to the end."""

from __future__ import annotations

import time
from collections.abc import Callable

from pymavlink import mavutil

from ..errors import LinkTimeout, MissionRejected
from .link import Link

__all__ = ["command", "start_mission", "wait_mission_end", "vehicle_position"]

mav = mavutil.mavlink
_AUTO = {3: (mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3, 0), 12: (mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 4)}


def command(link: Link, target: tuple[int, int], cmd: int, *params: float, timeout_s: float = 3.0) -> None:
    """COMMAND_LONG until its COMMAND_ACK (resent every second); raise on refusal or silence."""
    p = list(params) + [0.0] * (7 - len(params))
    end = time.monotonic() + timeout_s
    next_send = 0.0
    while time.monotonic() < end:
        if time.monotonic() >= next_send:
            link.send_raw("command_long_send", target[0], target[1], cmd, 0, *p)
            next_send = time.monotonic() + 1.0
        m = link.recv(0.1)
        if m is not None and m.get_type() == "COMMAND_ACK" and m.command == cmd:
            if m.result != mav.MAV_RESULT_ACCEPTED:
                raise MissionRejected(f"command {cmd} refused (MAV_RESULT {m.result})", m.result, 0)
            return
    raise LinkTimeout(f"command {cmd}: no COMMAND_ACK within {timeout_s:g} s")


def start_mission(link: Link, target: tuple[int, int], autopilot: int) -> None:
    """AUTO mode, arm, MISSION_START."""
    base, main, sub = _AUTO.get(autopilot, _AUTO[3])
    command(link, target, mav.MAV_CMD_DO_SET_MODE, base, main, sub)
    command(link, target, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(link, target, mav.MAV_CMD_MISSION_START, 0, 0)


def wait_mission_end(
    link: Link, target: tuple[int, int], timeout_s: float, on_progress: Callable[[int], None] | None = None
) -> None:
    """Until the vehicle has flown the mission and disarmed (its HEARTBEAT no longer armed)."""
    end = time.monotonic() + timeout_s
    was_armed = False
    while time.monotonic() < end:
        m = link.recv(0.2)
        if m is None or m.get_srcSystem() != target[0]:
            continue
        t = m.get_type()
        if t == "MISSION_ITEM_REACHED" and on_progress is not None:
            on_progress(m.seq)
        elif t == "HEARTBEAT" and m.type != mav.MAV_TYPE_GCS:
            armed = bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            if was_armed and not armed:
                return
            was_armed = was_armed or armed
    raise LinkTimeout(f"the mission did not end within {timeout_s:g} s")


def vehicle_position(link: Link, target: tuple[int, int], timeout_s: float = 3.0) -> tuple[float, float] | None:
    """The vehicle's (lat, lon) from its GLOBAL_POSITION_INT, or None when it sends none in time."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = link.recv(0.2)
        if m is not None and m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == target[0]:
            return m.lat / 1e7, m.lon / 1e7
    return None
