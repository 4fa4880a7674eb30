"""The MISSION_ITEM_INT record and the MAVLink numbers this project uses."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum
from functools import cache

__all__ = ["MissionItem", "Cmd", "Frame", "MissionType", "has_location", "item", "waypoints"]


class Cmd(IntEnum):
    """MAV_CMD values (common.xml; DO_SPRAYER from ardupilotmega.xml); names as in the dialect without
    the ``MAV_CMD_`` prefix (a test checks each against pymavlink's)."""

    NAV_WAYPOINT = 16
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_ARC_WAYPOINT = 36
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_RELAY = 181
    DO_SET_SERVO = 183
    DO_SET_ACTUATOR = 187
    DO_SPRAYER = 216
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


class Frame(IntEnum):
    """MAV_FRAME values."""

    GLOBAL = 0
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11  # superseded (2024-03) by GLOBAL_TERRAIN_ALT; still read


class MissionType:
    """MAV_MISSION_TYPE values (plain ints, not an IntEnum: mission/validate.py keys a dict by them and
    looks items' int mission_type up in it)."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


# hasLocation of the commands this project writes, so that planning never loads pymavlink's
# dialect (30 ms); a test checks this against the dialect for every Cmd
OWN_LOCATED: frozenset[int] = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.NAV_ARC_WAYPOINT,
        Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        Cmd.NAV_FENCE_CIRCLE_INCLUSION,
        Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
        Cmd.NAV_RALLY_POINT,
    }
)
_OWN = frozenset(int(c) for c in Cmd)


@cache
def _location_commands() -> frozenset[int]:
    """Every MAV_CMD the dialect marks ``hasLocation`` (read once; pymavlink is imported only here,
    on first use, for a command that is not one of ours)."""
    from pymavlink.dialects.v20 import ardupilotmega as dialect

    return frozenset(n for n, e in dialect.enums["MAV_CMD"].items() if getattr(e, "has_location", False))


def has_location(command: int) -> bool:
    """Whether x/y/z of ``command`` are a position (MAVLink's ``hasLocation``), as MAVProxy reads it."""
    if command in _OWN:
        return command in OWN_LOCATED
    return command in _location_commands()


@dataclass(frozen=True, slots=True)
class MissionItem:
    """Exactly the fields of MAVLink's MISSION_ITEM_INT; x/y are degE7 for global frames."""

    target_system: int
    target_component: int
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    @property
    def has_position(self) -> bool:
        return has_location(self.command)

    def wire(self) -> tuple[int, int, int, int, int, float, float, float, float, int, int, float, int]:
        """The fields after the target ids, in MAVLink's MISSION_ITEM_INT order (seq ... mission_type)."""
        return (
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x,
            self.y,
            self.z,
            self.mission_type,
        )

    def renumbered(self, seq: int) -> MissionItem:
        return replace(self, seq=seq)

    def same_as(self, other: MissionItem, float_tol: float = 0.0) -> bool:
        """Field-by-field equality, NaN equal to NaN, floats within ``float_tol`` (for float32 round trips)."""
        for name in self.__dataclass_fields__:
            a, b = getattr(self, name), getattr(other, name)
            if isinstance(a, float) or isinstance(b, float):
                fa, fb = float(a), float(b)
                if math.isnan(fa) and math.isnan(fb):
                    continue
                if not math.isclose(fa, fb, rel_tol=float_tol, abs_tol=float_tol):
                    return False
            elif a != b:
                return False
        return True


def item(
    seq: int,
    command: int,
    *,
    frame: int = Frame.GLOBAL_RELATIVE_ALT,
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    x: int = 0,
    y: int = 0,
    z: float = 0.0,
    mission_type: int = MissionType.MISSION,
    current: int = 0,
) -> MissionItem:
    """A MissionItem with the usual defaults: target 0/0; autocontinue on for mission items, off for
    fence and rally items (where it has no meaning; QGC and MAVSDK leave it 0)."""
    p1, p2, p3, p4 = (float(v) for v in params)
    auto = 1 if mission_type == MissionType.MISSION else 0
    return MissionItem(
        0, 0, seq, int(frame), int(command), current, auto, p1, p2, p3, p4, int(x), int(y), float(z), int(mission_type)
    )


def waypoints(seq: int, frame: int, x: list[int], y: list[int], z: float, yaw: float) -> list[MissionItem]:
    """``item(seq + k, NAV_WAYPOINT, frame=frame, params=(0, 0, 0, yaw), x=x[k], y=y[k], z=z)`` for
    each k: the legs of a whole mission at once, built without ``item``'s conversions per item."""
    f, wp, zz, p4 = int(frame), int(Cmd.NAV_WAYPOINT), float(z), float(yaw)
    return [
        MissionItem(0, 0, seq + k, f, wp, 0, 1, 0.0, 0.0, 0.0, p4, int(xk), int(yk), zz, MissionType.MISSION)
        for k, (xk, yk) in enumerate(zip(x, y))
    ]
