"""What a vehicle gives back for what it was sent: the documented normalisations, the comparison, and
a plain statement of what it now holds."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..mission.items import Cmd, Frame, MissionItem, MissionType
from ..mission.profiles import AutopilotProfile
from .protocol import type_name

__all__ = [
    "normalised",
    "compare_items",
    "describe_holdings",
    "PX4_KEPT_PARAMS",
    "ARDUPILOT_KEPT_PARAMS",
    "ardupilot_stored",
    "FLOAT_FIELDS",
]

FLOAT_FIELDS = ("param1", "param2", "param3", "param4", "z")
_COMPARED = ("seq", "frame", "command", "autocontinue", *FLOAT_FIELDS[:4], "x", "y", "z", "mission_type")

# MAV_FRAME_GLOBAL_INT / _RELATIVE_ALT_INT mean the same as their float twins; vehicles answer in
# whichever the request used (PX4 in INT mode reads 3 back as 6 and 0 as 5; ArduPilot 6 as 3).
_SAME_FRAME = {
    Frame.GLOBAL_INT: Frame.GLOBAL,
    Frame.GLOBAL_RELATIVE_ALT_INT: Frame.GLOBAL_RELATIVE_ALT,
    Frame.GLOBAL_TERRAIN_ALT_INT: Frame.GLOBAL_TERRAIN_ALT,  # ArduPilot answers 10 for either
}

# PX4 stores a parsed mission_item_s, not the MAVLink item: per command, the params it keeps
# (mavlink_mission.cpp, parse_/format_mavlink_mission_item); the others read back as 0.
PX4_KEPT_PARAMS: dict[int, tuple[int, ...]] = {
    Cmd.NAV_WAYPOINT: (1, 2, 4),
    Cmd.NAV_TAKEOFF: (4,),
    Cmd.NAV_LAND: (2, 4),
    Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION: (1,),
    Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION: (1,),
    Cmd.NAV_FENCE_CIRCLE_INCLUSION: (1,),
    Cmd.NAV_FENCE_CIRCLE_EXCLUSION: (1,),
    Cmd.NAV_RALLY_POINT: (),
}


# ArduPilot's AP_Mission keeps a Mission_Command, not the MAVLink item: for the copter nav commands
# we send, only param1 survives (mavlink_int_to_mission_cmd / mission_cmd_to_mavlink_int), and
# NAV_LAND's param4 comes back as the sign of what was sent (+1 for 0 or NaN: the deepstall yaw
# direction flag). Other commands keep their params.
ARDUPILOT_KEPT_PARAMS: dict[int, tuple[int, ...]] = {
    Cmd.NAV_WAYPOINT: (1,),
    Cmd.NAV_TAKEOFF: (1,),
    Cmd.NAV_LAND: (1,),
}


def ardupilot_stored(it: MissionItem) -> MissionItem:
    """``it`` as ArduCopter stores it and reads it back (params it does not keep become 0)."""
    kept = ARDUPILOT_KEPT_PARAMS.get(it.command)
    if kept is None:
        return it
    p = [getattr(it, f"param{k}") if k in kept else 0.0 for k in (1, 2, 3, 4)]
    if it.command == Cmd.NAV_LAND:
        p[3] = -1.0 if it.param4 < 0.0 else 1.0  # NaN < 0 is False: +1, as AP_Mission's default
    return replace(it, param1=p[0], param2=p[1], param3=p[2], param4=p[3])


def _f32(v: float) -> float:
    return float(np.float32(v))


def _deg_f32(v: int) -> int:
    """A degE7 coordinate after a trip through the float MISSION_ITEM (degrees as float32)."""
    return round(float(np.float32(v / 1e7)) * 1e7)


def normalised(it: MissionItem, profile: AutopilotProfile, as_float: bool = False) -> MissionItem:
    """An item as the comparison sees it: floats as float32 (the wire format), target ids and frame
    spelling dropped, and the autopilot's documented read-back changes applied.

    ArduPilot: items without a position come back in frame 0, nav commands keep only the params
    AP_Mission stores (``ardupilot_stored``). PX4: only the params it keeps (the
    rest are 0), yaw wrapped to [0, 360). ``as_float``: positions as the float MISSION_ITEM carries them.
    """
    out = replace(
        it,
        target_system=0,
        target_component=0,
        current=0,
        frame=int(_SAME_FRAME.get(Frame(it.frame), it.frame)) if it.frame in Frame._value2member_map_ else it.frame,
        param1=_f32(it.param1),
        param2=_f32(it.param2),
        param3=_f32(it.param3),
        param4=_f32(it.param4),
        z=_f32(it.z),
    )
    if profile.name == "ardupilot":
        if not out.has_position and out.frame == Frame.MISSION:
            out = replace(out, frame=Frame.GLOBAL)
        if out.mission_type == MissionType.MISSION:
            out = ardupilot_stored(out)
    elif profile.name == "px4" and out.command in PX4_KEPT_PARAMS:
        kept = PX4_KEPT_PARAMS[out.command]
        p = [getattr(out, f"param{k}") if k in kept else 0.0 for k in (1, 2, 3, 4)]
        if 4 in kept and not math.isnan(p[3]):
            p[3] = _f32(p[3] % 360.0)
        out = replace(out, param1=p[0], param2=p[1], param3=p[2], param4=p[3])
    if as_float and out.has_position and out.frame != Frame.MISSION:
        out = replace(out, x=_deg_f32(out.x), y=_deg_f32(out.y))
    return out


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def compare_items(
    sent: list[MissionItem],
    got: list[MissionItem],
    profile: AutopilotProfile,
    mission_type: int,
    as_float: bool = False,
) -> list[str]:
    """Differences, item by item (empty when identical after the documented normalisations)."""
    if len(sent) != len(got):
        return [f"{len(got)} items on the vehicle, {len(sent)} sent"]
    diffs = []
    for a, b in zip(sent, got):
        if _home(profile, mission_type, a.seq):
            continue  # ArduPilot replaces item 0 with its own home
        na, nb = normalised(a, profile, as_float), normalised(b, profile, as_float)
        for name in _COMPARED:
            va, vb = getattr(na, name), getattr(nb, name)
            if not _same(va, vb):
                diffs.append(f"item {a.seq}: {name} sent {va!r}, vehicle has {vb!r}")
    return diffs


def _home(profile: AutopilotProfile, mission_type: int, seq: int) -> bool:
    return profile.home_at_seq0 and mission_type == MissionType.MISSION and seq == 0


def describe_holdings(
    sent: list[MissionItem], got: list[MissionItem] | None, profile: AutopilotProfile, mission_type: int
) -> str:
    """What the vehicle holds of this type, in words, against what was being uploaded."""
    kind = type_name(mission_type)
    if got is None:
        return f"what the vehicle holds as {kind} is unknown (the read-back failed too)"
    if not got:
        return f"the vehicle now holds no {kind} items"
    lead = 0
    for a, b in zip(sent, got):
        if not _home(profile, mission_type, a.seq) and compare_items([a], [b], profile, mission_type):
            break
        lead += 1
    if lead == len(got) == len(sent):
        return f"the vehicle holds all {len(sent)} {kind} items of this upload"
    if lead <= (1 if _home(profile, mission_type, 0) else 0):
        return f"the vehicle now holds {len(got)} {kind} items, none from this upload (its previous {kind}?)"
    return (
        f"the vehicle now holds {len(got)} {kind} items: the first {lead} from this upload, then "
        f"{len(got) - lead} that are not (part new, part its previous {kind}: do not fly it)"
    )
