"""Flying a mission: arm, AUTO mode, MISSION_START, and following it to the end."""

from __future__ import annotations

from collections.abc import Callable

from ..errors import LinkTimeout
from .messages import Autopilot, CommandLong, Heartbeat, ItemReached, MavType, MissionCurrent, Position
from .session import Transport, Vehicle, send_command

__all__ = ["start_mission", "wait_mission_end", "vehicle_position", "last_item_reached", "airborne_position"]

MAV_CMD_REQUEST_MESSAGE, MISSION_CURRENT_ID = 512, 42

MAV_CMD_DO_SET_MODE, MAV_CMD_COMPONENT_ARM_DISARM, MAV_CMD_MISSION_START = 176, 400, 300
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MAV_MODE_FLAG_SAFETY_ARMED = 1, 128
_AUTO = {
    Autopilot.ARDUPILOTMEGA: (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3, 0),
    Autopilot.PX4: (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 4),
}


def start_mission(link: Transport, vehicle: Vehicle) -> None:
    """AUTO mode, arm, MISSION_START."""
    base, main, sub = _AUTO.get(vehicle.autopilot, _AUTO[Autopilot.ARDUPILOTMEGA])  # type: ignore[call-overload]
    send_command(link, vehicle, MAV_CMD_DO_SET_MODE, base, main, sub)
    send_command(link, vehicle, MAV_CMD_COMPONENT_ARM_DISARM, 1)
    send_command(link, vehicle, MAV_CMD_MISSION_START, 0, 0)


def wait_mission_end(
    link: Transport, vehicle: Vehicle, timeout_s: float, on_progress: Callable[[int], None] | None = None
) -> None:
    """Until the vehicle has flown the mission and disarmed (its HEARTBEAT no longer armed)."""
    end = link.now() + timeout_s
    was_armed = False
    while link.now() < end:
        rx = link.receive(0.2)
        if rx is None or rx.src != vehicle.target:
            continue
        if isinstance(rx.msg, ItemReached) and on_progress is not None:
            on_progress(rx.msg.seq)
        elif isinstance(rx.msg, Heartbeat) and rx.msg.vehicle_type != MavType.GCS:
            armed = bool(rx.msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
            if was_armed and not armed:
                return
            was_armed = was_armed or armed
    raise LinkTimeout(f"the mission did not end within {timeout_s:g} s")


def vehicle_position(link: Transport, vehicle: Vehicle, timeout_s: float = 3.0) -> tuple[float, float] | None:
    """The vehicle's (lat, lon) from its GLOBAL_POSITION_INT, or None when it sends none in time."""
    end = link.now() + timeout_s
    while link.now() < end:
        rx = link.receive(0.2)
        if rx is not None and isinstance(rx.msg, Position) and rx.src == vehicle.target:
            return rx.msg.lat_deg, rx.msg.lon_deg
    return None


def last_item_reached(link: Transport, vehicle: Vehicle, timeout_s: float = 3.0) -> int | None:
    """The last mission item the vehicle reached: the latest MISSION_ITEM_REACHED heard, else the
    item before its MISSION_CURRENT (asked for once with MAV_CMD_REQUEST_MESSAGE; ArduPilot also
    streams it, and keeps it after leaving AUTO). None when it says neither within ``timeout_s``."""
    link.send(CommandLong(MAV_CMD_REQUEST_MESSAGE, (float(MISSION_CURRENT_ID),) + (0.0,) * 6), vehicle.target)
    end = link.now() + timeout_s
    reached: int | None = None
    current: int | None = None
    while link.now() < end and (reached is None or current is None):
        rx = link.receive(0.1)
        if rx is None or rx.src != vehicle.target:
            continue
        if isinstance(rx.msg, ItemReached):
            reached = rx.msg.seq if reached is None else max(reached, rx.msg.seq)
        elif isinstance(rx.msg, MissionCurrent):
            current = rx.msg.seq
    if reached is not None and (current is None or reached >= current - 1):
        return reached
    return None if current is None else max(0, current - 1)


def airborne_position(
    link: Transport, vehicle: Vehicle, timeout_s: float = 2.0, min_alt_m: float = 1.0
) -> tuple[float, float] | None:
    """The vehicle's (lat, lon) while it is in the air (at least ``min_alt_m`` above home, e.g.
    hovering where it stopped); None when it is on the ground, or says nothing in time."""
    where = position_above_home(link, vehicle, timeout_s)
    if where is None or where[2] is None or where[2] < min_alt_m:
        return None
    return where[0], where[1]


def position_above_home(
    link: Transport, vehicle: Vehicle, timeout_s: float = 2.0
) -> tuple[float, float, float | None] | None:
    """The vehicle's next GLOBAL_POSITION_INT: (lat, lon, metres above home); None if it says nothing in time."""
    end = link.now() + timeout_s
    while link.now() < end:
        rx = link.receive(0.2)
        if rx is not None and isinstance(rx.msg, Position) and rx.src == vehicle.target:
            return rx.msg.lat_deg, rx.msg.lon_deg, rx.msg.alt_rel_m
    return None
