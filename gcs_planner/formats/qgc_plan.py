"""QGroundControl .plan files (fileType Plan, version 1; mission 2, geoFence 2, rallyPoints 2)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from typing import Any

from ..errors import InputError
from ..mission.bundle import MissionBundle
from ..mission.items import Cmd, Frame, MissionItem, MissionType, item
from ..mission.profiles import PROFILES, AutopilotProfile

__all__ = ["dump_plan", "load_plan"]

_QUADROTOR = 2  # MAV_TYPE_QUADROTOR, QGC's vehicleType for a multicopter
# QGC's AltitudeMode (QGroundControlQmlGlobal::AltMode): 0 mixed (globalPlanAltitudeMode only),
# 1 relative to home (frame 3), 4 terrain frame (QGC writes MAV_FRAME_GLOBAL_TERRAIN_ALT, 10)
_ALT_MIXED, _ALT_RELATIVE, _ALT_TERRAIN_FRAME = 0, 1, 4
_TERRAIN = (Frame.GLOBAL_TERRAIN_ALT, Frame.GLOBAL_TERRAIN_ALT_INT)


def _altitude_mode(it: MissionItem) -> int:
    return _ALT_TERRAIN_FRAME if it.frame in _TERRAIN else _ALT_RELATIVE


def _plan_altitude_mode(items: tuple[MissionItem, ...]) -> int:
    """The plan's mode: that of every positioned item when they agree, else mixed."""
    modes = {_altitude_mode(it) for it in items if it.has_position}
    return modes.pop() if len(modes) == 1 else _ALT_RELATIVE if not modes else _ALT_MIXED


def _num(v: float) -> float | None:
    return None if math.isnan(v) else v


def _simple(it: MissionItem, jump_id: int) -> dict[str, Any]:
    if it.frame == Frame.MISSION:
        pos: list[float | None] = [float(it.x), float(it.y), _num(it.z)]
    else:
        pos = [it.x / 1e7, it.y / 1e7, _num(it.z)]
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": _num(it.z),
        "AltitudeMode": _altitude_mode(it),
        "autoContinue": bool(it.autocontinue),
        "command": it.command,
        "doJumpId": jump_id,
        "frame": it.frame,
        "params": [_num(it.param1), _num(it.param2), _num(it.param3), _num(it.param4), *pos],
        "type": "SimpleItem",
    }


def dump_plan(bundle: MissionBundle) -> str:
    """The bundle as a .plan document (ArduPilot's home item goes to plannedHomePosition)."""
    polygons: list[dict[str, Any]] = []
    circles: list[dict[str, Any]] = []
    fence = list(bundle.fence)
    i = 0
    while i < len(fence):
        f = fence[i]
        if f.command in (Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            n = int(f.param1)
            polygons.append(
                {
                    "inclusion": f.command == Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    "polygon": [[v.x / 1e7, v.y / 1e7] for v in fence[i : i + n]],
                    "version": 1,
                }
            )
            i += n
            continue
        circles.append(
            {
                "circle": {"center": [f.x / 1e7, f.y / 1e7], "radius": f.param1},
                "inclusion": f.command == Cmd.NAV_FENCE_CIRCLE_INCLUSION,
                "version": 1,
            }
        )
        i += 1
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "groundStation": "gcs-plan",
        "mission": {
            "cruiseSpeed": bundle.cruise_speed_m_s,
            "firmwareType": bundle.profile.autopilot_id,
            "globalPlanAltitudeMode": _plan_altitude_mode(bundle.flight_items),
            "hoverSpeed": bundle.cruise_speed_m_s,
            "items": [_simple(it, k + 1) for k, it in enumerate(bundle.flight_items)],
            "plannedHomePosition": [bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m],
            "vehicleType": _QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [[r.x / 1e7, r.y / 1e7, r.z] for r in bundle.rally], "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def _float(v: Any, source: str, key: str) -> float:
    if v is None:
        return math.nan
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(source, key, f"expected a number or null, got {v!r}")
    return float(v)


def _section(doc: dict[str, Any], name: str, version: int, source: str, required: bool = True) -> dict[str, Any]:
    sec = doc.get(name)
    if sec is None and not required:
        return {}
    if not isinstance(sec, dict):
        raise InputError(source, name, "missing (expected an object)")
    if sec.get("version") != version:
        raise InputError(source, f"{name}.version", f"expected {version}, got {sec.get('version')!r}")
    return sec


def load_plan(text: str, source: str = "<plan>", profile: AutopilotProfile | None = None) -> MissionBundle:
    """Read a .plan document; the profile comes from firmwareType unless given."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(source, "file", f"not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise InputError(source, "fileType", 'expected "Plan" (a QGroundControl plan file)')
    if doc.get("version") != 1:
        raise InputError(source, "version", f"expected 1, got {doc.get('version')!r}")
    mission = _section(doc, "mission", 2, source)
    if profile is None:
        fw = mission.get("firmwareType")
        by_id = {p.autopilot_id: p for p in PROFILES.values()}
        if fw not in by_id:
            raise InputError(source, "mission.firmwareType", f"expected 3 (ArduPilot) or 12 (PX4), got {fw!r}")
        profile = by_id[fw]
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3 and all(isinstance(v, (int, float)) for v in home)):
        raise InputError(source, "mission.plannedHomePosition", f"expected [lat, lon, alt], got {home!r}")
    if not (-90.0 <= home[0] <= 90.0 and -180.0 <= home[1] <= 180.0):
        why = f"expected lat within [-90, 90] and lon within [-180, 180], got {home!r}"
        raise InputError(source, "mission.plannedHomePosition", why)
    items: list[MissionItem] = []
    if profile.home_at_seq0:
        items.append(
            item(
                0,
                Cmd.NAV_WAYPOINT,
                frame=Frame.GLOBAL,
                x=round(home[0] * 1e7),
                y=round(home[1] * 1e7),
                z=float(home[2]),
            )
        )
    raw_items = mission.get("items")
    if not isinstance(raw_items, list):
        raise InputError(source, "mission.items", "missing (expected a list)")
    for k, raw in enumerate(raw_items):
        key = f"mission.items[{k}]"
        if not isinstance(raw, dict) or raw.get("type") != "SimpleItem":
            raise InputError(source, key, "expected a SimpleItem (complex items are not supported)")
        params = raw.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise InputError(source, f"{key}.params", "expected 7 numbers or nulls")
        for name in ("command", "frame"):
            if not isinstance(raw.get(name), int):
                raise InputError(source, f"{key}.{name}", f"expected an integer, got {raw.get(name)!r}")
        frame = raw["frame"]
        p = [_float(v, source, f"{key}.params[{i}]") for i, v in enumerate(params)]
        if frame == Frame.MISSION:
            x, y = int(0 if math.isnan(p[4]) else p[4]), int(0 if math.isnan(p[5]) else p[5])
        else:
            x, y = (0 if math.isnan(v) else round(v * 1e7) for v in p[4:6])
        it = item(len(items), raw["command"], frame=frame, params=(p[0], p[1], p[2], p[3]), x=x, y=y, z=p[6])
        items.append(replace(it, autocontinue=1 if raw.get("autoContinue", True) else 0))
    if len(items) > (1 if profile.home_at_seq0 else 0):
        first = 1 if profile.home_at_seq0 else 0
        items[first] = replace(items[first], current=1)
    fence = _load_fence(_section(doc, "geoFence", 2, source, required=False), source)
    rally = _load_rally(_section(doc, "rallyPoints", 2, source, required=False), source)
    speed = mission.get("cruiseSpeed", 0.0)
    return MissionBundle(
        profile,
        float(home[0]),
        float(home[1]),
        float(home[2]),
        float(speed) if isinstance(speed, (int, float)) else 0.0,
        tuple(items),
        fence,
        rally,
    )


def _latlon(v: Any, source: str, key: str) -> tuple[int, int]:
    if not (isinstance(v, list) and len(v) >= 2 and all(isinstance(c, (int, float)) for c in v[:2])):
        raise InputError(source, key, f"expected [lat, lon], got {v!r}")
    return round(v[0] * 1e7), round(v[1] * 1e7)


def _load_fence(sec: dict[str, Any], source: str) -> tuple[MissionItem, ...]:
    out: list[MissionItem] = []
    for k, poly in enumerate(sec.get("polygons", [])):
        pts = poly.get("polygon", []) if isinstance(poly, dict) else []
        cmd = (
            Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION
            if poly.get("inclusion", True)
            else Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        )
        for v in pts:
            x, y = _latlon(v, source, f"geoFence.polygons[{k}]")
            out.append(
                item(
                    len(out),
                    cmd,
                    frame=Frame.GLOBAL,
                    params=(float(len(pts)), 0, 0, 0),
                    x=x,
                    y=y,
                    mission_type=MissionType.FENCE,
                )
            )
    for k, c in enumerate(sec.get("circles", [])):
        circle = c.get("circle", {}) if isinstance(c, dict) else {}
        x, y = _latlon(circle.get("center"), source, f"geoFence.circles[{k}].center")
        r = _float(circle.get("radius"), source, f"geoFence.circles[{k}].radius")
        cmd = Cmd.NAV_FENCE_CIRCLE_INCLUSION if c.get("inclusion") else Cmd.NAV_FENCE_CIRCLE_EXCLUSION
        out.append(
            item(len(out), cmd, frame=Frame.GLOBAL, params=(r, 0, 0, 0), x=x, y=y, mission_type=MissionType.FENCE)
        )
    return _first_current(out)


def _load_rally(sec: dict[str, Any], source: str) -> tuple[MissionItem, ...]:
    out = []
    for k, p in enumerate(sec.get("points", [])):
        x, y = _latlon(p, source, f"rallyPoints.points[{k}]")
        z = _float(p[2] if len(p) > 2 else 0.0, source, f"rallyPoints.points[{k}]")
        out.append(item(k, Cmd.NAV_RALLY_POINT, x=x, y=y, z=z, mission_type=MissionType.RALLY))
    return _first_current(out)


def _first_current(items: list[MissionItem]) -> tuple[MissionItem, ...]:
    if items:
        items[0] = replace(items[0], current=1)
    return tuple(items)
