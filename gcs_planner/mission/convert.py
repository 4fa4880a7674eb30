"""Route (analytic segments with speeds and spray flags) -> MAVLink mission items."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..core.legs import straight_through_next
from ..core.route import Route
from ..core.segments import Arc
from ..geo import LocalFrame
from .densify import arc_waypoints, touch_angles
from .items import Cmd, Frame, MissionItem, MissionType, item, waypoints
from .profiles import AutopilotProfile

__all__ = ["SprayOutput", "MissionSettings", "route_to_mission", "waypoint_xy"]


@dataclass(frozen=True, slots=True)
class SprayOutput:
    """How the pump is switched: DO_SPRAYER (ArduPilot), a servo PWM, a relay, or (PX4) an actuator."""

    kind: str = "sprayer"  # sprayer | servo | relay | actuator
    channel: int = 0  # servo, relay or actuator number
    on_pwm: int = 1900
    off_pwm: int = 1100

    def command(self, on: bool) -> tuple[int, tuple[float, float, float, float]]:
        if self.kind == "actuator":
            # MAV_CMD_DO_SET_ACTUATOR: params 1-4 are actuators 1-4 of set 0 (-1..1; NaN leaves one alone).
            # Actuators 5 and 6 travel as the integer x, y of MISSION_ITEM_INT and cannot be NaN: they
            # are sent as 0, so the pump must be on actuator 1-4 and 5-6 unused (see the README).
            values = [math.nan] * 4
            values[self.channel - 1] = 1.0 if on else -1.0
            return Cmd.DO_SET_ACTUATOR, (values[0], values[1], values[2], values[3])
        if self.kind == "servo":
            return Cmd.DO_SET_SERVO, (float(self.channel), float(self.on_pwm if on else self.off_pwm), 0.0, 0.0)
        if self.kind == "relay":
            return Cmd.DO_SET_RELAY, (float(self.channel), 1.0 if on else 0.0, 0.0, 0.0)
        return Cmd.DO_SPRAYER, (1.0 if on else 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class MissionSettings:
    """How a route becomes items ([mission] and [vehicle] keys)."""

    altitude_m: float
    chord_tolerance_m: float = 0.1
    min_waypoint_spacing_m: float = 0.3
    arc_mode: str = "waypoints"  # waypoints | arc (MAV_CMD_NAV_ARC_WAYPOINT, ArduCopter 4.7+)
    end: str = "rtl"  # rtl | land
    spray: SprayOutput = SprayOutput()
    altitude_frame: str = "relative"  # relative (above home) | terrain (above the ground below)

    @property
    def nav_frame(self) -> Frame:
        """The frame of every positioned item but ArduPilot's home: MAV_FRAME_GLOBAL_RELATIVE_ALT or,
        for terrain, MAV_FRAME_GLOBAL_TERRAIN_ALT (10; MAVLink superseded its _INT twin 11 in 2024 and
        ArduPilot answers 10 for either)."""
        return Frame.GLOBAL_TERRAIN_ALT if self.altitude_frame == "terrain" else Frame.GLOBAL_RELATIVE_ALT


def _degs_e7(values_deg: np.ndarray) -> np.ndarray:
    """Degrees -> degE7, each rounded half to even (as ``round`` rounds)."""
    out: np.ndarray = np.rint(np.asarray(values_deg, dtype=float) * 1e7).astype(np.int64)
    return out


def route_to_mission(
    route: Route, frame: LocalFrame, profile: AutopilotProfile, settings: MissionSettings
) -> list[MissionItem]:
    """The mission items flying ``route``.

    - ArduPilot: item 0 is home (MAV_FRAME_GLOBAL, altitude AMSL); PX4 has none;
    - NAV_TAKEOFF to the spray altitude at home, then DO_CHANGE_SPEED to the first leg's speed;
    - a straight segment is one NAV_WAYPOINT at its end (none where the next one goes on along its
      line at the same speed with the same pump command); an arc is the corners of a polygon
      circumscribing it (see ``densify``) or, with ``arc_mode = "arc"``, one NAV_ARC_WAYPOINT
      (param1 = arc angle in degrees, positive clockwise);
    - DO_CHANGE_SPEED (ground speed, m/s, throttle unchanged) before every leg whose speed
      differs, and the spray command before every leg where the pump switches;
    - RTL or LAND at the end. Positions in ``settings.nav_frame`` (relative to home, or to the
      terrain) with lat/lon in degE7.
    """
    nav = settings.nav_frame
    if nav == Frame.GLOBAL_TERRAIN_ALT and not profile.terrain_frame:
        raise ValueError(f"{profile.name} takes no terrain-relative altitudes in missions")
    yaw = math.nan if profile.nan_yaw else 0.0
    alt = settings.altitude_m
    home_ll = frame.to_geo(np.array([route.home]))[0]
    hx, hy = _degs_e7(home_ll).tolist()
    out: list[MissionItem] = []
    zones = (
        np.array([z.center for z in route.plan.zones], dtype=float).reshape(-1, 2),
        np.array([z.radius_m for z in route.plan.zones], dtype=float),
    )

    def add(command: int, **kw: object) -> None:
        out.append(item(len(out), command, **kw))  # type: ignore[arg-type]

    def add_do(command: int, params: tuple[float, float, float, float]) -> None:
        add(command, frame=Frame.MISSION, params=params)

    geo = _leg_positions(route, zones, settings, frame)
    if profile.home_at_seq0:
        add(Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=hx, y=hy, z=frame.alt_m)
    first = len(out)
    add(Cmd.NAV_TAKEOFF, frame=nav, params=(0.0, 0.0, 0.0, yaw), x=hx, y=hy, z=alt)
    speed: float | None = None
    spraying = False
    real = [r for r in route.segments if r.segment.length_m > 1e-9]
    through = straight_through_next(real).tolist()
    for k, r in enumerate(real):
        seg = r.segment
        if speed is None or not math.isclose(r.speed_m_s, speed, rel_tol=1e-9):
            add_do(Cmd.DO_CHANGE_SPEED, (1.0, float(r.speed_m_s), -1.0, 0.0))
            speed = r.speed_m_s
        if r.pump != spraying:
            add_do(*settings.spray.command(r.pump))
            spraying = r.pump
        if isinstance(seg, Arc) and settings.arc_mode == "arc":
            x, y = next(geo)
            angle = -math.degrees(seg.sweep_rad)  # MAVLink: positive clockwise
            add(Cmd.NAV_ARC_WAYPOINT, frame=nav, params=(angle, 0, 0, 0), x=x[0], y=y[0], z=alt)
            continue
        x, y = next(geo)  # consumed for every leg, in order
        if through[k]:
            continue  # on along the same line: no waypoint (the vehicle would brake towards it)
        out += waypoints(len(out), nav, x, y, alt, yaw)
    if spraying:
        add_do(*settings.spray.command(False))
    if settings.end == "land":
        add(Cmd.NAV_LAND, frame=nav, params=(0.0, 0.0, 0.0, yaw), x=hx, y=hy, z=0.0)
    else:
        add(Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION)
    out[first] = replace(out[first], current=1)  # as QGC and MAVSDK mark the first item
    return out


def _leg_positions(
    route: Route, zones: tuple[np.ndarray, np.ndarray], settings: MissionSettings, frame: LocalFrame
) -> Iterator[tuple[list[int], list[int]]]:
    """Each flown leg's waypoints as (lat, lon) degE7 lists, in order: one pyproj call for them all."""
    pts: list[list[tuple[float, float]]] = []
    real = [r.segment for r in route.segments if r.segment.length_m > 1e-9]
    densified = settings.arc_mode != "arc"
    arcs = [seg for seg in real if isinstance(seg, Arc)] if densified else []
    tol, spacing = settings.chord_tolerance_m, settings.min_waypoint_spacing_m
    reach = 2.0 * tol  # zones this close to an arc: its polygon touches it there
    touch = iter(touch_angles(arcs, *zones, _zones_near(arcs, zones, reach), reach))
    for seg in real:
        pts.append(arc_waypoints(seg, tol, spacing, next(touch)) if isinstance(seg, Arc) and densified else [seg.end])
    if not pts:
        return iter(())
    e7 = _degs_e7(frame.to_geo(np.array([p for leg in pts for p in leg], dtype=float)))
    lat, lon = e7[:, 0].tolist(), e7[:, 1].tolist()
    cut = np.concatenate(([0], np.cumsum([len(leg) for leg in pts]))).tolist()
    return ((lat[a:b], lon[a:b]) for a, b in zip(cut[:-1], cut[1:]))


def _zones_near(arcs: list[Arc], zones: tuple[np.ndarray, np.ndarray], reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The (arc, zone) index pairs, sorted by arc then zone, whose zone circle may come within
    ``reach_m`` of the arc's circle: one bulk query of a tree of the zones' boxes."""
    centers, radii = zones
    if not arcs or not len(radii):
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    tree = shapely.STRtree(shapely.box(*(centers - radii[:, None]).T, *(centers + radii[:, None]).T))
    reach = np.array([a.radius_m for a in arcs]) + reach_m
    c = np.array([a.center for a in arcs])
    arc_i, zone_i = tree.query(shapely.box(*(c - reach[:, None]).T, *(c + reach[:, None]).T))
    by = np.lexsort((zone_i, arc_i))
    return arc_i[by], zone_i[by]


def waypoint_xy(items: list[MissionItem], frame: LocalFrame) -> np.ndarray:
    """Local (x, y) of the items that have a position, in order (for checks and plots)."""
    ll = np.array([(i.lat_deg, i.lon_deg) for i in items if i.has_position and i.mission_type == MissionType.MISSION])
    return frame.to_local(ll) if len(ll) else np.empty((0, 2))
