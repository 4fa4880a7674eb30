"""What each autopilot takes: capacities, supported commands, and its home-item convention."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .items import Cmd

__all__ = ["AutopilotProfile", "PROFILES", "AUTOPILOT_NAMES", "profile_named"]

_FENCE = frozenset(
    {
        Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        Cmd.NAV_FENCE_CIRCLE_INCLUSION,
        Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
    }
)


@dataclass(frozen=True, slots=True)
class AutopilotProfile:
    """An autopilot family's mission conventions and limits (overridable in the mission file)."""

    name: str
    autopilot_id: int  # MAV_AUTOPILOT (also QGC's firmwareType): 3 ArduPilot, 12 PX4, 0 generic
    home_at_seq0: bool  # ArduPilot keeps home as mission item 0
    mission_capacity: int
    fence_capacity: int
    max_fence_circles: int
    max_fence_vertices: int  # per polygon
    rally_capacity: int
    commands: frozenset[int]
    nan_yaw: bool  # NaN yaw (param4) means "keep the heading mode" on this autopilot
    terrain_frame: bool  # takes MAV_FRAME_GLOBAL_TERRAIN_ALT (altitude above the ground) in missions

    def with_overrides(self, **limits: int) -> AutopilotProfile:
        """The profile with some capacities replaced (``mission_capacity=1000``, ...)."""
        unknown = set(limits) - {
            "mission_capacity",
            "fence_capacity",
            "max_fence_circles",
            "max_fence_vertices",
            "rally_capacity",
        }
        if unknown:
            raise ValueError(f"not a capacity: {', '.join(sorted(unknown))}")
        return replace(self, **limits)  # type: ignore[arg-type]


# ArduPilot copter as measured on ArduCopter 4.7 SITL (650 items without SD-card storage; fence
# 70 items in all, 42 exclusion circles, 69 vertices per polygon). Rally: AP_Rally's default.
ARDUPILOT = AutopilotProfile(
    name="ardupilot",
    autopilot_id=3,
    home_at_seq0=True,
    mission_capacity=650,
    fence_capacity=70,
    max_fence_circles=42,
    max_fence_vertices=69,
    rally_capacity=10,
    commands=frozenset(
        {
            Cmd.NAV_WAYPOINT,
            Cmd.NAV_RETURN_TO_LAUNCH,
            Cmd.NAV_LAND,
            Cmd.NAV_TAKEOFF,
            Cmd.NAV_ARC_WAYPOINT,
            Cmd.DO_JUMP,
            Cmd.DO_CHANGE_SPEED,
            Cmd.DO_SET_RELAY,
            Cmd.DO_SET_SERVO,
            Cmd.DO_SPRAYER,
            Cmd.NAV_RALLY_POINT,
        }
    )
    | _FENCE,
    nan_yaw=False,
    terrain_frame=True,  # AP_Mission: frames 10 and 11, flown with terrain data or a rangefinder
)

# PX4: 500 mission items (dataman default). It has no DO_SPRAYER and no NAV_ARC_WAYPOINT; fence and
# rally limits here are conservative assumptions, not measurements: override them if yours differ.
# PX4's mission parser (src/modules/mavlink/mavlink_mission.cpp, parse_mavlink_mission_item) takes
# DO_SET_ACTUATOR (in MAV_FRAME_MISSION) for outputs and refuses DO_SET_SERVO / DO_SET_RELAY with
# MAV_MISSION_UNSUPPORTED, so the pump is an actuator (`spray_output = { actuator = N }`). The same
# parser takes positions only in frames 0, 3 (5, 6 as MISSION_ITEM_INT) and answers any other frame,
# terrain frames 10 / 11 included, with MAV_MISSION_UNSUPPORTED_FRAME.
PX4 = AutopilotProfile(
    name="px4",
    autopilot_id=12,
    home_at_seq0=False,
    mission_capacity=500,
    fence_capacity=64,
    max_fence_circles=32,
    max_fence_vertices=64,
    rally_capacity=8,
    commands=frozenset(
        {
            Cmd.NAV_WAYPOINT,
            Cmd.NAV_RETURN_TO_LAUNCH,
            Cmd.NAV_LAND,
            Cmd.NAV_TAKEOFF,
            Cmd.DO_JUMP,
            Cmd.DO_CHANGE_SPEED,
            Cmd.DO_SET_ACTUATOR,
            Cmd.NAV_RALLY_POINT,
        }
    )
    | _FENCE,
    nan_yaw=True,
    terrain_frame=False,
)

# Any other MAVLink autopilot (MAV_AUTOPILOT_GENERIC, e.g. MAVSDK's MissionRawServer): no home item,
# items read back exactly as sent, every command this project emits. Its limits are unknown here:
# the protocol's (seq is a uint16), so the vehicle's own NO_SPACE decides; override them if known.
_SEQ_MAX = 65535
GENERIC = replace(
    PX4,
    name="generic",
    autopilot_id=0,
    commands=frozenset(Cmd),
    nan_yaw=False,
    terrain_frame=True,
    mission_capacity=_SEQ_MAX,
    fence_capacity=_SEQ_MAX,
    max_fence_circles=_SEQ_MAX,
    max_fence_vertices=_SEQ_MAX,
    rally_capacity=_SEQ_MAX,
)

PROFILES = {p.name: p for p in (ARDUPILOT, PX4, GENERIC)}

AUTOPILOT_NAMES = {3: "ArduPilot", 12: "PX4", 0: "a generic MAVLink autopilot"}


def profile_named(name: str) -> AutopilotProfile:
    if name not in PROFILES:
        raise ValueError(f"autopilot must be one of {', '.join(PROFILES)}, got {name!r}")
    return PROFILES[name]
