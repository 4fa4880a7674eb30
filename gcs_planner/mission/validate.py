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
    for items in (bundle.mission, bundle.fence, bundle.rally):
        out += _commands_and_frames(items, p)
        out += _positions(items, checks)
    flown = _flight_points(bundle, checks.frame)  # one projection for both checks
    out += _legs(bundle, checks, flown)
    out += _speeds_and_turns(bundle, checks, flown)
    out += _spray_balance(bundle.mission, checks)
    out += _jumps(bundle.mission)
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


def _commands_and_frames(items: tuple[MissionItem, ...], p: AutopilotProfile) -> list[Finding]:
    out = []
    for it in items:
        if it.command not in p.commands:
            out.append(_f("unsupported-command", it, f"command {it.command} is not supported by {p.name}"))
        elif it.has_position and it.frame in _TERRAIN_FRAMES and not p.terrain_frame:
            out.append(_f("unsupported-frame", it, f"terrain frame {it.frame}: {p.name} takes none in missions"))
        elif it.has_position and it.frame not in _NAV_FRAMES | _TERRAIN_FRAMES:
            out.append(_f("unsupported-frame", it, f"frame {it.frame} for a position command"))
    return out


def _positions(items: tuple[MissionItem, ...], checks: Checks) -> list[Finding]:
    out = []
    for it in items:
        if not (it.has_position or it.mission_type == MissionType.FENCE):
            continue
        if not (-90.0 <= it.lat_deg <= 90.0 and -180.0 <= it.lon_deg <= 180.0) or (it.x == 0 and it.y == 0):
            out.append(_f("position", it, f"lat {it.lat_deg:.7f}, lon {it.lon_deg:.7f} is not a valid position"))
        if it.frame in _ABOVE_GROUND and it.command in (Cmd.NAV_WAYPOINT, Cmd.NAV_TAKEOFF, Cmd.NAV_ARC_WAYPOINT):
            if not 0.0 < it.z <= checks.max_altitude_m:
                above = "the terrain" if it.frame in _TERRAIN_FRAMES else "home"
                out.append(
                    _f("altitude", it, f"{it.z:.2f} m above {above}, expected within (0, {checks.max_altitude_m:g}] m")
                )
    return out


def _flight_points(b: MissionBundle, frame: LocalFrame) -> list[tuple[MissionItem, tuple[float, float], float]]:
    """(item, local position, arc angle deg or 0) of every item the vehicle flies to, home first."""
    start = 1 if b.profile.home_at_seq0 else 0
    flies = (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT, Cmd.NAV_LAND, Cmd.NAV_TAKEOFF, Cmd.NAV_RETURN_TO_LAUNCH)
    flown = [it for it in b.mission[start:] if it.command in flies]
    # home and every position in one projection call (each point is projected on its own either way)
    latlon = [(b.home_lat_deg, b.home_lon_deg)] + [
        (it.lat_deg, it.lon_deg) for it in flown if it.command != Cmd.NAV_RETURN_TO_LAUNCH
    ]
    local = [(float(x), float(y)) for x, y in frame.to_local(np.array(latlon))]
    home, at = local[0], iter(local[1:])
    pts: list[tuple[MissionItem, tuple[float, float], float]] = []
    for it in flown:
        if it.command == Cmd.NAV_RETURN_TO_LAUNCH:
            pts.append((it, home, 0.0))
        else:
            pts.append((it, next(at), it.param1 if it.command == Cmd.NAV_ARC_WAYPOINT else 0.0))
    if not b.mission:
        return []
    return [(b.mission[0], home, 0.0), *pts]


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


def _leg_lines(pts: list[tuple[MissionItem, tuple[float, float], float]]) -> np.ndarray:
    """``_leg_line`` of every leg between consecutive ``pts``: the straight ones built in bulk."""
    xy = np.array([p for _, p, _ in pts], dtype=float)
    arc = np.array([deg for _, _, deg in pts[1:]], dtype=float)
    a, c = xy[:-1], xy[1:]
    straight = (arc == 0.0) & np.any(a != c, axis=1)
    legs = np.empty(len(arc), dtype=object)
    legs[straight] = shapely.linestrings(np.stack((a[straight], c[straight]), axis=1))
    for k in np.flatnonzero(~straight):
        legs[k] = _leg_line(pts[k][1], pts[k + 1][1], pts[k + 1][2])
    return legs


def _legs(
    b: MissionBundle, checks: Checks, flown: list[tuple[MissionItem, tuple[float, float], float]] | None = None
) -> list[Finding]:
    """Legs against the zones, hole polygons and inclusion fence: all legs in bulk, an STRtree
    of the legs picking the few each zone or polygon can reach."""
    pts = _flight_points(b, checks.frame) if flown is None else flown
    if len(pts) < 2:
        return []
    legs = _leg_lines(pts)
    items = [it for it, _, _ in pts[1:]]
    ends = shapely.points([c for _, c, _ in pts[1:]])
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
            msg = f"leg leaves the inclusion fence (waypoint {far:.2f} m from its edge)"
            found.append((int(k), len(checks.circles) + len(checks.exclusion_polygons), _f("fence", items[k], msg)))
    return [f for _, _, f in sorted(found, key=lambda x: (x[0], x[1]))]


def _deflection(a: tuple[float, float], m: tuple[float, float], c: tuple[float, float]) -> float:
    h1 = math.atan2(m[1] - a[1], m[0] - a[0])
    h2 = math.atan2(c[1] - m[1], c[0] - m[0])
    return abs(math.remainder(h2 - h1, 2 * math.pi))


def _implied_radii(pts: list[tuple[float, float]]) -> list[float]:
    """The tightest radius the vehicle must fly at each inner waypoint to round it within its legs.

    Rounding corner i with a circle of radius r uses r tan(phi_i / 2) of each leg; a leg between two
    corners is shared by both, so r_i <= L / (tan(phi_i / 2) + tan(phi_j / 2)) on each leg. On a
    polygon circumscribing an arc of radius R this gives exactly R.
    """
    n = len(pts)
    phi = [0.0]
    for i in range(1, n - 1):
        # degE7 rounding moves each point by up to POSITION_NOISE_M: give the turn that benefit of doubt
        noise = 2 * POSITION_NOISE_M * (1 / math.dist(pts[i - 1], pts[i]) + 1 / math.dist(pts[i], pts[i + 1]))
        phi.append(max(0.0, _deflection(pts[i - 1], pts[i], pts[i + 1]) - noise))
    phi.append(0.0)
    half = [math.tan(min(p, math.pi - 1e-9) / 2) for p in phi]
    radii = []
    for i in range(1, n - 1):
        if phi[i] < 1e-6:
            radii.append(math.inf)
            continue
        before = math.dist(pts[i - 1], pts[i]) / (half[i] + half[i - 1])
        after = math.dist(pts[i], pts[i + 1]) / (half[i] + half[i + 1])
        radii.append(min(before, after))
    return radii


def _speeds_and_turns(
    b: MissionBundle, checks: Checks, flown: list[tuple[MissionItem, tuple[float, float], float]] | None = None
) -> list[Finding]:
    out: list[Finding] = []
    lim = checks.limits
    speed_at: dict[int, float] = {}
    speed = lim.speed_m_s if lim else math.nan
    for it in b.mission:
        if it.command == Cmd.DO_CHANGE_SPEED:
            if not it.param2 > 0:
                out.append(_f("speed", it, f"speed {it.param2:g} m/s, expected > 0"))
            elif lim is not None and it.param2 > lim.speed_m_s * 1.001:
                out.append(_f("speed", it, f"speed {it.param2:g} m/s above the vehicle's {lim.speed_m_s:g} m/s"))
            elif lim is not None and it.param2 < lim.min_speed_m_s * 0.999:
                out.append(
                    _f("speed", it, f"speed {it.param2:g} m/s below the vehicle's minimum {lim.min_speed_m_s:g} m/s")
                )
            speed = it.param2 if it.param2 > 0 else speed
        speed_at[it.seq] = speed
    if lim is None:
        return out
    flown = _flight_points(b, checks.frame) if flown is None else flown
    pts = [p for p in flown[1:] if p[0].command == Cmd.NAV_WAYPOINT]
    # points a few cm apart are one corner: degE7 rounding would bend their tiny legs
    kept = [pts[0]] if pts else []
    for p in pts[1:]:
        if math.dist(p[1], kept[-1][1]) >= 0.05:
            kept.append(p)
    radii = _implied_radii([p[1] for p in kept])
    for (it, _, _), r in zip(kept[1:-1], radii):
        v = speed_at.get(it.seq, lim.speed_m_s)
        need = lim.radius_at(v)
        if r < need * (1.0 - TURN_TOLERANCE):
            out.append(
                _f(
                    "turn",
                    it,
                    f"the waypoints turn at radius {r:.2f} m, at {v:g} m/s the vehicle needs "
                    f"{need:.2f} m (tolerance {100 * TURN_TOLERANCE:.0f} %)",
                )
            )
    return out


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


def _spray_balance(items: tuple[MissionItem, ...], checks: Checks) -> list[Finding]:
    out: list[Finding] = []
    on_since: MissionItem | None = None
    for it in items:
        if it.command not in _SPRAY:
            continue
        on = _spray_on(it, checks)
        if on and on_since is not None:
            out.append(_f("spray", it, f"spray on again, already on since item {on_since.seq}"))
        if not on and on_since is None:
            out.append(_f("spray", it, "spray off while already off"))
        on_since = it if on else None
    if on_since is not None:
        out.append(_f("spray", on_since, "spray switched on here is never switched off"))
    return out


def _jumps(items: tuple[MissionItem, ...]) -> list[Finding]:
    out = []
    for it in items:
        if it.command == Cmd.DO_JUMP:
            target = int(it.param1)
            if not 0 <= target < len(items) or target == it.seq:
                out.append(
                    _f("jump", it, f"DO_JUMP to item {target}, expected another item within 0..{len(items) - 1}")
                )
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
