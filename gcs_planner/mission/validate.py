"""Dry-run checks of a mission bundle: what would make an autopilot refuse it, or fly it unsafely."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from ..core.vehicle import VehicleLimits
from ..geo import LocalFrame
from .bundle import MissionBundle
from .item_arrays import ItemColumns, among, on_earth
from .items import Cmd, Frame, MissionItem, MissionType
from .profiles import AutopilotProfile

__all__ = ["Finding", "Checks", "validate_bundle", "checks_from_fence", "LEG_TOLERANCE_M", "TURN_TOLERANCE"]

LEG_TOLERANCE_M = 0.02  # degE7 rounding moves a point by up to ~1 cm
TURN_TOLERANCE = 0.05  # on top of the position noise below
POSITION_NOISE_M = 0.006  # half a degE7 step of longitude (1.1 cm at the equator), rounded up
_TYPE_NAMES = {MissionType.MISSION: "mission", MissionType.FENCE: "fence", MissionType.RALLY: "rally"}
_NAV_FRAMES = {Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT_INT}
_TERRAIN_FRAMES = {Frame.GLOBAL_TERRAIN_ALT, Frame.GLOBAL_TERRAIN_ALT_INT}
# altitudes above home or above the ground: both within (0, max_altitude]
_ABOVE_GROUND = {Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT} | _TERRAIN_FRAMES
_SPRAY = {Cmd.DO_SPRAYER, Cmd.DO_SET_SERVO, Cmd.DO_SET_RELAY, Cmd.DO_SET_ACTUATOR}
_CLIMBS = (Cmd.NAV_WAYPOINT, Cmd.NAV_TAKEOFF, Cmd.NAV_ARC_WAYPOINT)  # their altitude must be above ground
_FLIES = (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT, Cmd.NAV_LAND, Cmd.NAV_TAKEOFF, Cmd.NAV_RETURN_TO_LAUNCH)


@dataclass(frozen=True, slots=True)
class Finding:
    """One problem: which check, which item (seq, list) and the numbers."""

    check: str
    seq: int | None
    mission_type: str
    message: str

    def __str__(self) -> str:
        where = f"{self.mission_type} item {self.seq}" if self.seq is not None else self.mission_type
        return f"{where}: {self.check}: {self.message}"


@dataclass(frozen=True, slots=True)
class Checks:
    """What to check against. Zones and areas in local metres of ``frame``."""

    frame: LocalFrame
    circles: tuple[tuple[str, tuple[float, float], float], ...] = ()  # (name, centre, radius)
    exclusion_polygons: tuple[Polygon, ...] = ()
    inclusion: Polygon | None = None
    max_altitude_m: float = 120.0
    limits: VehicleLimits | None = None  # for the turn-radius and speed checks
    spray_pwm: tuple[int, int] | None = None  # (on, off) for a servo-driven pump
    skipped: tuple[str, ...] = field(default=())


def validate_bundle(bundle: MissionBundle, checks: Checks) -> list[Finding]:
    """Every finding, in item order per check."""
    p = bundle.profile
    out: list[Finding] = []
    out += _capacities(bundle, p)
    mission = ItemColumns.of(bundle.mission)
    for items, cols in (
        (bundle.mission, mission),
        (bundle.fence, ItemColumns.of(bundle.fence)),
        (bundle.rally, ItemColumns.of(bundle.rally)),
    ):
        out += _commands_and_frames(items, cols, p)
        out += _positions(items, cols, checks)
    flown = _flight_points(bundle, mission, checks.frame)  # one projection for both checks
    out += _legs(checks, flown)
    out += _speeds_and_turns(bundle, mission, checks, flown)
    out += _spray_balance(bundle.mission, mission, checks)
    out += _jumps(bundle.mission, mission)
    return out


def _f(check: str, it: MissionItem | None, message: str, mission_type: int = MissionType.MISSION) -> Finding:
    mt = it.mission_type if it is not None else mission_type
    return Finding(check, it.seq if it is not None else None, _TYPE_NAMES.get(mt, str(mt)), message)


def _capacities(b: MissionBundle, p: AutopilotProfile) -> list[Finding]:
    out = []
    for items, cap, mt in (
        (b.mission, p.mission_capacity, 0),
        (b.fence, p.fence_capacity, 1),
        (b.rally, p.rally_capacity, 2),
    ):
        if len(items) > cap:
            out.append(_f("capacity", None, f"{len(items)} items, {p.name} takes at most {cap}", mt))
    circles = [f for f in b.fence if f.command in (Cmd.NAV_FENCE_CIRCLE_EXCLUSION, Cmd.NAV_FENCE_CIRCLE_INCLUSION)]
    if len(circles) > p.max_fence_circles:
        out.append(
            _f(
                "capacity",
                None,
                f"{len(circles)} fence circles, {p.name} takes at most {p.max_fence_circles}",
                MissionType.FENCE,
            )
        )
    for f in b.fence:
        if f.command in (Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            if f.param1 > p.max_fence_vertices:
                out.append(
                    _f(
                        "capacity",
                        f,
                        f"polygon of {int(f.param1)} vertices, {p.name} takes at most {p.max_fence_vertices}",
                    )
                )
                break
    return out


def _commands_and_frames(items: tuple[MissionItem, ...], cols: ItemColumns, p: AutopilotProfile) -> list[Finding]:
    unsupported = ~cols.where(p.commands)
    terrain = cols.located & among(cols.frame, _TERRAIN_FRAMES)
    bad_frame = cols.located & ~among(cols.frame, _NAV_FRAMES | _TERRAIN_FRAMES)
    out = []
    for i in np.flatnonzero(unsupported | (terrain & (not p.terrain_frame)) | bad_frame).tolist():
        it = items[i]
        if unsupported[i]:
            out.append(_f("unsupported-command", it, f"command {it.command} is not supported by {p.name}"))
        elif terrain[i]:
            out.append(_f("unsupported-frame", it, f"terrain frame {it.frame}: {p.name} takes none in missions"))
        else:
            out.append(_f("unsupported-frame", it, f"frame {it.frame} for a position command"))
    return out


def _positions(items: tuple[MissionItem, ...], cols: ItemColumns, checks: Checks) -> list[Finding]:
    placed = cols.located | (cols.mission_type == MissionType.FENCE)
    valid = on_earth(cols.x / 1e7, cols.y / 1e7) & ~((cols.x == 0) & (cols.y == 0))  # MissionItem.lat_deg, lon_deg
    climbs = among(cols.frame, _ABOVE_GROUND) & cols.where(_CLIMBS)
    bad_alt = climbs & ~((0.0 < cols.z) & (cols.z <= checks.max_altitude_m))  # NaN too
    out = []
    for i in np.flatnonzero(placed & (~valid | bad_alt)).tolist():
        it = items[i]
        if not valid[i]:
            out.append(_f("position", it, f"lat {it.lat_deg:.7f}, lon {it.lon_deg:.7f} is not a valid position"))
        if bad_alt[i]:
            above = "the terrain" if it.frame in _TERRAIN_FRAMES else "home"
            out.append(
                _f("altitude", it, f"{it.z:.2f} m above {above}, expected within (0, {checks.max_altitude_m:g}] m")
            )
    return out


@dataclass(frozen=True, slots=True)
class _Flown:
    """Every item the vehicle flies to, home first: the item, its local position, its arc angle
    (degrees, 0 for a straight leg)."""

    items: list[MissionItem]
    xy: np.ndarray
    arc_deg: np.ndarray
    lost: np.ndarray  # the item is no position (off the earth: the position check reports it)


def _flight_points(b: MissionBundle, cols: ItemColumns, frame: LocalFrame) -> _Flown:
    """The points the mission flies through, home first (RTL flies home)."""
    if not b.mission:
        return _Flown([], np.empty((0, 2)), np.empty(0), np.empty(0, dtype=bool))
    start = 1 if b.profile.home_at_seq0 else 0
    at = np.flatnonzero(cols.where(_FLIES))
    at = at[at >= start]
    rtl = cols.command[at] == Cmd.NAV_RETURN_TO_LAUNCH
    # home and every position in one projection call (each point is projected on its own either way)
    ll = np.column_stack((cols.x, cols.y))[at] / 1e7
    local = frame.to_local(np.vstack(([(b.home_lat_deg, b.home_lon_deg)], ll[~rtl])))
    xy = np.empty((len(at) + 1, 2))
    xy[0] = local[0]
    xy[1:][~rtl] = local[1:]
    xy[1:][rtl] = local[0]
    arc = np.zeros(len(at) + 1)
    arc[1:] = np.where(cols.command[at] == Cmd.NAV_ARC_WAYPOINT, cols.param1[at], 0.0)
    lost = np.asarray(~np.isfinite(xy).all(axis=1))
    lost[1:] |= ~rtl & ~on_earth(ll[:, 0], ll[:, 1])
    return _Flown([b.mission[0]] + [b.mission[i] for i in at.tolist()], xy, arc, lost)


def _leg_line(a: tuple[float, float], b: tuple[float, float], arc_deg: float) -> LineString:
    if arc_deg == 0.0 or math.dist(a, b) < 1e-9:
        return LineString([a, b]) if math.dist(a, b) > 0 else LineString([a, (a[0] + 1e-9, a[1])])
    # an arc from a to b turning arc_deg (positive clockwise)
    th = math.radians(-arc_deg)
    chord = math.dist(a, b)
    r = chord / (2 * math.sin(abs(th) / 2))
    mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    h = math.sqrt(max(0.0, r * r - (chord / 2) ** 2)) * (1 if abs(th) <= math.pi else -1)
    ux, uy = (b[0] - a[0]) / chord, (b[1] - a[1]) / chord
    sign = 1 if th > 0 else -1
    cx, cy = mx - sign * h * uy, my + sign * h * ux
    a0 = math.atan2(a[1] - cy, a[0] - cx)
    angles = a0 + np.linspace(0, th, 64)
    return LineString(np.column_stack((cx + r * np.cos(angles), cy + r * np.sin(angles))))


def _leg_lines(flown: _Flown) -> tuple[np.ndarray, np.ndarray]:
    """``_leg_line`` of every leg between consecutive flown points (the straight ones built in
    bulk), and which legs are lost: to or from an item that is no position, or an arc of no
    angle (None: GEOS refuses non-finite coordinates in its predicates)."""
    xy, arc = flown.xy, flown.arc_deg[1:]
    a, c = xy[:-1], xy[1:]
    lost = flown.lost[:-1] | flown.lost[1:] | ~np.isfinite(arc)
    straight = (arc == 0.0) & np.any(a != c, axis=1) & ~lost
    legs = np.empty(len(arc), dtype=object)
    legs[straight] = shapely.linestrings(np.stack((a[straight], c[straight]), axis=1))
    for k in np.flatnonzero(~straight & ~lost).tolist():
        legs[k] = _leg_line(tuple(xy[k].tolist()), tuple(xy[k + 1].tolist()), float(arc[k]))
    return legs, lost


def _legs(checks: Checks, flown: _Flown) -> list[Finding]:
    """Legs against the zones, hole polygons and inclusion fence: all legs in bulk, an STRtree
    of the legs picking the few each zone or polygon can reach."""
    if len(flown.items) < 2:
        return []
    legs, lost = _leg_lines(flown)  # a lost leg meets nothing, and leaves the fence
    items = flown.items[1:]
    ends = shapely.points(flown.xy[1:])
    tree = shapely.STRtree(legs)
    found: list[tuple[int, int, Finding]] = []  # (leg, order within the leg, finding)
    if checks.circles:
        centres = shapely.points([c for _, c, _ in checks.circles])
        reach = np.array([max(r - LEG_TOLERANCE_M, 0.0) for _, _, r in checks.circles])
        zone, leg = tree.query(centres, predicate="dwithin", distance=reach)
        d = shapely.distance(legs[leg], centres[zone])
        for z, k, dist in zip(zone, leg, d):
            name, centre, radius = checks.circles[z]
            if dist < radius - LEG_TOLERANCE_M:
                inside = shapely.distance(ends[k], centres[z]) < radius
                what = "waypoint is inside" if inside else "leg cuts through"
                msg = f"{what} zone {name!r}: {dist:.2f} m from its centre, radius {radius:.2f} m"
                found.append((int(k), int(z), _f("zone", items[k], msg)))
    if checks.exclusion_polygons:
        shrunk = np.array([poly.buffer(-LEG_TOLERANCE_M) for poly in checks.exclusion_polygons], dtype=object)
        poly_i, leg = tree.query(shrunk, predicate="intersects")
        for q, k in zip(poly_i, leg):
            found.append(
                (int(k), len(checks.circles) + int(q), _f("zone", items[k], f"leg enters exclusion polygon {q + 1}"))
            )
    if checks.inclusion is not None:
        inclusion = checks.inclusion.buffer(LEG_TOLERANCE_M)
        shapely.prepare(inclusion)
        for k in np.flatnonzero(~shapely.contains(inclusion, legs)):
            far = checks.inclusion.exterior.distance(ends[k])
            where = f"waypoint {far:.2f} m from its edge"
            if lost[k]:
                no_position = flown.lost[k] or flown.lost[k + 1]
                where = "to or from an item that is no position" if no_position else "an arc of no angle"
            msg = f"leg leaves the inclusion fence ({where})"
            found.append((int(k), len(checks.circles) + len(checks.exclusion_polygons), _f("fence", items[k], msg)))
    return [f for _, _, f in sorted(found, key=lambda x: (x[0], x[1]))]


def _implied_radii(xy: np.ndarray) -> np.ndarray:
    """The tightest radius the vehicle must fly at each inner waypoint of ``xy`` (N, 2) to round
    it within its legs.

    Rounding corner i with a circle of radius r uses r tan(phi_i / 2) of each leg; a leg between two
    corners is shared by both, so r_i <= L / (tan(phi_i / 2) + tan(phi_j / 2)) on each leg. On a
    polygon circumscribing an arc of radius R this gives exactly R.
    """
    if len(xy) < 3:
        return np.empty(0)
    d = np.diff(xy, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.remainder(heading[1:] - heading[:-1] + math.pi, 2.0 * math.pi) - math.pi)
    # degE7 rounding moves each point by up to POSITION_NOISE_M: give the turn that benefit of doubt
    noise = 2 * POSITION_NOISE_M * (1 / length[:-1] + 1 / length[1:])
    phi = np.concatenate(([0.0], np.maximum(0.0, turn - noise), [0.0]))
    half = np.tan(np.minimum(phi, math.pi - 1e-9) / 2)
    with np.errstate(divide="ignore"):  # a straight corner (phi 0 on both sides): no limit
        before = length[:-1] / (half[1:-1] + half[:-2])
        after = length[1:] / (half[1:-1] + half[2:])
    radii: np.ndarray = np.where(phi[1:-1] < 1e-6, math.inf, np.minimum(before, after))
    return radii


def _speeds_and_turns(b: MissionBundle, cols: ItemColumns, checks: Checks, flown: _Flown) -> list[Finding]:
    out: list[Finding] = []
    lim = checks.limits
    change = cols.command == Cmd.DO_CHANGE_SPEED
    for i in np.flatnonzero(change).tolist():
        it = b.mission[i]
        if not it.param2 > 0:
            out.append(_f("speed", it, f"speed {it.param2:g} m/s, expected > 0"))
        elif lim is not None and it.param2 > lim.speed_m_s * 1.001:
            out.append(_f("speed", it, f"speed {it.param2:g} m/s above the vehicle's {lim.speed_m_s:g} m/s"))
        elif lim is not None and it.param2 < lim.min_speed_m_s * 0.999:
            out.append(
                _f("speed", it, f"speed {it.param2:g} m/s below the vehicle's minimum {lim.min_speed_m_s:g} m/s")
            )
    if lim is None:
        return out
    # the speed in force at each item: the last valid DO_CHANGE_SPEED at or before it (by seq)
    last = np.maximum.accumulate(np.where(change & (cols.param2 > 0), np.arange(len(change)), -1))
    speeds = np.where(last >= 0, cols.param2[np.maximum(last, 0)], lim.speed_m_s)
    speed_at = dict(zip(cols.seq.tolist(), speeds.tolist()))
    # (an item that is no position is the position check's: no corner to turn)
    wp = [k for k, it in enumerate(flown.items) if k > 0 and it.command == Cmd.NAV_WAYPOINT and not flown.lost[k]]
    arcs = np.cumsum([it.command == Cmd.NAV_ARC_WAYPOINT for it in flown.items])
    # runs of straight legs (an arc item ends one: the arc is checked on its own below); points a
    # few cm apart are one corner (degE7 rounding would bend their tiny legs)
    runs: list[list[int]] = []
    prev = (0.0, 0.0)
    for k, (x, y) in zip(wp, flown.xy[wp].tolist()):
        if not runs or arcs[k - 1] != arcs[runs[-1][-1]]:
            runs.append([k])
        elif math.hypot(x - prev[0], y - prev[1]) >= 0.05:
            runs[-1].append(k)
        else:
            continue
        prev = (x, y)
    found: list[tuple[int, Finding]] = []
    tol = f"(tolerance {100 * TURN_TOLERANCE:.0f} %)"
    for run in runs:
        radii = _implied_radii(flown.xy[run])
        v = np.array([speed_at.get(flown.items[k].seq, lim.speed_m_s) for k in run[1:-1]])
        need = np.array([lim.radius_at(s) for s in v.tolist()])
        for j in np.flatnonzero(radii < need * (1.0 - TURN_TOLERANCE)).tolist():
            msg = f"the waypoints turn at radius {radii[j]:.2f} m, at {v[j]:g} m/s the vehicle needs {need[j]:.2f} m"
            msg += f" {tol}"
            found.append((run[j + 1], _f("turn", flown.items[run[j + 1]], msg)))
    for k in np.flatnonzero(np.diff(arcs, prepend=0) > 0).tolist():  # each arc: its radius from its chord
        it, angle = flown.items[k], math.radians(abs(flown.arc_deg[k]))
        chord = math.dist(flown.xy[k - 1], flown.xy[k])
        if flown.lost[k] or flown.lost[k - 1] or not math.isfinite(angle) or angle < 1e-9 or chord < 1e-9:
            continue  # reported by the position or fence check
        # degE7 rounding moves each end by up to POSITION_NOISE_M: the benefit of doubt, as for corners
        r = (chord + 2.0 * POSITION_NOISE_M) / (2.0 * math.sin(angle / 2.0))
        v_k = speed_at.get(it.seq, lim.speed_m_s)
        if r < lim.radius_at(v_k) * (1.0 - TURN_TOLERANCE):
            msg = (
                f"the arc turns at radius {r:.2f} m, at {v_k:g} m/s the vehicle needs {lim.radius_at(v_k):.2f} m {tol}"
            )
            found.append((k, _f("turn", it, msg)))
    return out + [f for _, f in sorted(found, key=lambda kf: kf[0])]


def _spray_on(it: MissionItem, checks: Checks) -> bool:
    if it.command == Cmd.DO_SET_SERVO and checks.spray_pwm is not None:
        return int(it.param2) == checks.spray_pwm[0]
    if it.command == Cmd.DO_SET_ACTUATOR:  # the pump's actuator is the one not left at NaN
        return any(p > 0 for p in (it.param1, it.param2, it.param3, it.param4) if not math.isnan(p))
    return (
        it.param1 > 0
        if it.command == Cmd.DO_SPRAYER
        else it.param2 > 0
        if it.command == Cmd.DO_SET_RELAY
        else (it.param2 > 1500)
    )


def _spray_balance(items: tuple[MissionItem, ...], cols: ItemColumns, checks: Checks) -> list[Finding]:
    out: list[Finding] = []
    on_since: MissionItem | None = None
    for i in np.flatnonzero(cols.where(_SPRAY)).tolist():
        it = items[i]
        on = _spray_on(it, checks)
        if on and on_since is not None:
            out.append(_f("spray", it, f"spray on again, already on since item {on_since.seq}"))
        if not on and on_since is None:
            out.append(_f("spray", it, "spray off while already off"))
        on_since = it if on else None
    if on_since is not None:
        out.append(_f("spray", on_since, "spray switched on here is never switched off"))
    return out


def _jumps(items: tuple[MissionItem, ...], cols: ItemColumns) -> list[Finding]:
    out = []
    for i in np.flatnonzero(cols.command == Cmd.DO_JUMP).tolist():
        it = items[i]
        target = int(it.param1)
        if not 0 <= target < len(items) or target == it.seq:
            out.append(_f("jump", it, f"DO_JUMP to item {target}, expected another item within 0..{len(items) - 1}"))
        if it.param2 < -1:
            out.append(_f("jump", it, f"repeat count {it.param2:g}, expected >= -1"))
    return out


def checks_from_fence(bundle: MissionBundle, max_altitude_m: float = 120.0) -> Checks:
    """Checks taken from the bundle's own geofence, in a frame at its planned home."""
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    circles, polygons, inclusion = [], [], None
    fence = list(bundle.fence)
    i = 0
    while i < len(fence):
        f = fence[i]
        if f.command in (Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION):
            n = max(1, int(f.param1))
            ring = frame.to_local(np.array([[v.lat_deg, v.lon_deg] for v in fence[i : i + n]]))
            poly = Polygon(ring) if len(ring) >= 3 else None
            if poly is not None and f.command == Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION:
                inclusion = poly if inclusion is None else inclusion.intersection(poly)
            elif poly is not None:
                polygons.append(poly)
            i += n
            continue
        if f.command == Cmd.NAV_FENCE_CIRCLE_EXCLUSION:
            c = frame.to_local(np.array([[f.lat_deg, f.lon_deg]]))[0]
            circles.append((f"fence circle {f.seq}", (float(c[0]), float(c[1])), float(f.param1)))
        i += 1
    return Checks(
        frame,
        tuple(circles),
        tuple(polygons),
        inclusion,
        max_altitude_m,
        skipped=("turn radius and speed limits (give --mission for the vehicle's limits)",),
    )
