"""Mission files (TOML, schema 1) -> a validated MissionSpec; every key is a row of ``schema.KEYS``."""

from __future__ import annotations

import tomllib
import warnings
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.validation import explain_validity

from ..core.modes import AltitudeFrame, Autopilot
from ..core.search import GeneticSearch
from ..errors import InputError, InputWarning
from ..geo import LocalFrame
from ..mission.convert import SprayOutput
from .model import (
    FieldSpec,
    MissionSection,
    MissionSpec,
    ObstacleSpec,
    PlannerSpec,
    SpraySection,
    VehicleSpec,
    enclosing_circle,
)
from .plausible import check_origin_near, check_plausible
from .reader import LatLon, Reader
from .schema import key, keys_of

if TYPE_CHECKING:  # a field from a GeoJSON or KML file: its reader loads when one is given
    from ..formats.field_files import GeoField

__all__ = ["load_mission", "parse_mission"]

_LIMITS = ("mission_capacity", "fence_capacity", "max_fence_circles", "max_fence_vertices", "rally_capacity")
_FIELD_KINDS = ("polygon", "geojson", "kml")


def load_mission(path: str | Path) -> MissionSpec:
    """Read and validate a mission file; raises InputError naming the file and key."""
    source = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise InputError(source, "file", f"cannot read ({exc.strerror or exc})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(source, "file", "not UTF-8 text (expected a TOML mission file)") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "file", f"not valid TOML ({exc})") from None
    spec = parse_mission(data, source, Path(path).parent)
    for w in spec.warnings:
        warnings.warn(f"{source}: {w}", InputWarning, stacklevel=2)
    return spec


def parse_mission(data: dict[str, Any], source: str = "<mission>", folder: Path | None = None) -> MissionSpec:
    """Validate already-parsed TOML data; field files are looked up relative to ``folder``.

    Impossible values raise InputError; implausible ones plan, listed in ``spec.warnings``.
    """
    rd = Reader(source)
    top = _values(rd, data, "")
    mission, places = _mission(rd, top["mission"])
    vehicle = _vehicle(rd, top["vehicle"])
    field, field_key, geo_obstacles, mission = _field(rd, top["field"], mission, folder or Path("."))
    mission = _places(rd, mission, places)
    obstacles = _obstacles(rd, top["obstacles"], geo_obstacles)
    planner = _planner(rd, top["planner"])
    spray = SpraySection(**_attrs(_values(rd, top["spray"], "spray"), "spray"))
    _check_sortie_keys(rd, vehicle, spray)
    if mission.autopilot == Autopilot.PX4 and vehicle.spray.kind != "actuator":
        raise rd.fail(
            "[vehicle] spray_output",
            "PX4 missions take neither DO_SPRAYER nor DO_SET_SERVO / DO_SET_RELAY: give { actuator = N } "
            "(MAV_CMD_DO_SET_ACTUATOR, the pump on actuator 1-4)",
        )
    if mission.autopilot == Autopilot.PX4 and mission.altitude_frame == AltitudeFrame.TERRAIN:
        raise rd.fail(
            "[mission] altitude_frame",
            'PX4 refuses terrain frames in missions (MAV_MISSION_UNSUPPORTED_FRAME): expected "relative" for PX4',
        )
    if mission.autopilot != Autopilot.PX4 and vehicle.spray.kind == "actuator":
        raise rd.fail(
            "[vehicle] spray_output.actuator",
            "MAV_CMD_DO_SET_ACTUATOR is the PX4 way; for ArduPilot give servo, relay or nothing (DO_SPRAYER)",
        )
    spec = MissionSpec(source, field, vehicle, obstacles, planner, mission, spray)
    check_plausible(spec, rd, field_key)
    return replace(spec, warnings=tuple(rd.warnings))


def _values(rd: Reader, t: dict[str, Any], section: str, label: str | None = None) -> dict[str, Any]:
    """Every key of ``section`` read from ``t`` (defaults filled in); unknown keys refused."""
    rd.known(t, section, label)
    return {k.name: rd.get(t, k, None if label is None else f"{label}{k.name}") for k in keys_of(section)}


def _attrs(values: dict[str, Any], section: str) -> dict[str, Any]:
    """The values whose rows name a spec field, keyed by that field."""
    return {k.attr: values[k.name] for k in keys_of(section) if k.attr}


def _mission(rd: Reader, t: dict[str, Any]) -> tuple[MissionSection, dict[str, LatLon]]:
    """The [mission] table; home / refill given in lat/lon come back apart, placed by ``_places``."""
    v = _values(rd, t, "mission")
    places = {name: v.pop(name) for name in ("home", "refill") if isinstance(v[name], LatLon)}
    v.update(dict.fromkeys(places))
    origin = None
    if "origin" in t:
        lat, lon = (v["origin"].get(k) for k in ("lat", "lon"))
        if all(isinstance(c, (int, float)) for c in (lat, lon)) and abs(lon) <= 90 < abs(lat) <= 180:
            raise rd.fail(
                "[mission] origin.lat",
                f"expected a number >= -90 and <= 90 (deg), got {lat} (lon {lon} would fit: lat and lon swapped?)",
            )
        o = _values(rd, v["origin"], "mission.origin")
        origin = (o["lat"], o["lon"], o["alt"])
    limits = {k: v[k] for k in _LIMITS if v[k] is not None}
    return MissionSection(origin=origin, limits=limits, **_attrs(v, "mission")), places


def _places(rd: Reader, mission: MissionSection, places: dict[str, LatLon]) -> MissionSection:
    """Home / refill given in lat/lon, in local metres of the mission's origin."""
    if not places:
        return mission
    if mission.origin is None:
        name = next(iter(places))
        raise rd.fail(
            f"[mission] {name}",
            "given in lat/lon, which needs [mission] origin = { lat, lon, alt } to place it "
            "(expected the origin, or [x, y] in local metres)",
        )
    frame = LocalFrame(*mission.origin)

    def local(name: str) -> tuple[float, float] | None:
        p = places.get(name)
        if p is None:
            return getattr(mission, name)  # type: ignore[no-any-return]
        ((x, y),) = frame.to_local(np.array([[p.lat_deg, p.lon_deg]]))
        return float(x), float(y)

    return replace(mission, home=local("home"), refill=local("refill"))


def _field(
    rd: Reader, t: dict[str, Any], mission: MissionSection, folder: Path
) -> tuple[FieldSpec, str, list[ObstacleSpec], MissionSection]:
    v = _values(rd, t, "field")
    given = [k for k in _FIELD_KINDS if k in t]
    if len(given) != 1:
        raise rd.fail(
            "[field]",
            "expected exactly one of polygon (local metres), geojson or kml (a file), "
            f"got {', '.join(given) or 'none'}",
        )
    kind = given[0]
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()
    obstacles: list[ObstacleSpec] = []
    parts = 1
    if kind == "polygon":
        pts = v["polygon"]
    else:
        geo, mission = _geo_field(rd, kind, v[kind], mission, folder)
        assert mission.origin is not None
        frame = LocalFrame(*mission.origin)
        part = max(geo.parts, key=lambda p: Polygon(p.exterior).area)
        parts = len(geo.parts)
        pts = _local(frame, part.exterior)
        holes = tuple(_local(frame, h) for h in part.holes)
        for o in geo.obstacles:
            if o.point is not None and o.radius_m is not None:
                row = key("obstacles", "radius")
                if row.warn_low is not None and o.radius_m < row.warn_low:
                    rd.warn(
                        f"[field] {kind} {o.name}",
                        f"radius {o.radius_m:g} m is implausibly small (under {row.warn_low:g} m): {row.warn_hint}",
                    )
                ((x, y),) = frame.to_local(np.array([o.point]))
                obstacles.append(ObstacleSpec(o.name, (float(x), float(y)), o.radius_m))
            elif o.outline is not None:
                ring = _local(frame, o.outline)
                obstacles.append(_polygon_obstacle(rd, f"[field] {kind} {o.name}", o.name, ring))
            elif o.line is not None and o.width_m is not None:
                line = _local(frame, o.line)
                obstacles.append(_line_obstacle(rd, f"[field] {kind} {o.name}", o.name, line, o.width_m))
    where = f"[field] {kind}"
    poly = Polygon(pts)
    if not poly.is_valid:
        raise rd.fail(
            where, f"not a simple polygon ({explain_validity(poly)}); expected non-self-intersecting vertices in order"
        )
    if poly.area <= 0.0:
        raise rd.fail(where, "has zero area")
    if parts > 1:
        raise rd.fail(where, f"a MultiPolygon of {parts} parts: plan each part as its own mission")
    holes += v["holes"] or ()
    _check_holes(rd, poly, holes, where if kind != "polygon" or not v["holes"] else "[field] holes")
    return FieldSpec(pts, holes=holes, parts=parts, **_attrs(v, "field")), where, obstacles, mission


def _check_holes(rd: Reader, field: Polygon, holes: tuple[tuple[tuple[float, float], ...], ...], where: str) -> None:
    """Every hole inside the field, no two overlapping (a valid polygon with holes)."""
    for k, h in enumerate(holes):
        if not field.contains(Polygon(h)):
            raise rd.fail(where, f"hole {k + 1} is not inside the field; expected holes within the field's boundary")
    with_holes = Polygon(field.exterior.coords, holes)
    if holes and not with_holes.is_valid:
        raise rd.fail(where, f"holes overlap or touch ({explain_validity(with_holes)}); expected separate holes")


def _local(frame: LocalFrame, ring: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    """A (lat, lon) ring in local metres."""
    return tuple((float(x), float(y)) for x, y in frame.to_local(np.array(ring)))


def _geo_field(
    rd: Reader, kind: str, name: str, mission: MissionSection, folder: Path
) -> tuple[GeoField, MissionSection]:
    from ..formats.field_files import load_geojson_field, load_kml_field

    path = (folder / name) if not Path(name).is_absolute() else Path(name)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise rd.fail(f"[field] {kind}", f"cannot read {path} ({getattr(exc, 'strerror', None) or exc})") from None
    geo = (load_geojson_field if kind == "geojson" else load_kml_field)(text, str(path))
    given = mission.origin is not None
    if mission.origin is None:  # default origin: the field's first vertex, at sea level
        lat, lon = geo.parts[0].exterior[0]
        mission = replace(mission, origin=(lat, lon, 0.0))
    assert mission.origin is not None
    latlon = np.array([p for part in geo.parts for p in part.exterior])
    check_origin_near(rd, f"[field] {kind}", latlon, mission.origin[:2], given)
    return geo, mission


def _vehicle(rd: Reader, t: dict[str, Any]) -> VehicleSpec:
    v = _values(rd, t, "vehicle")
    return VehicleSpec(spray=_spray(rd, v["spray_output"]), **_attrs(v, "vehicle"))


def _check_sortie_keys(rd: Reader, v: VehicleSpec, spray: SpraySection) -> None:
    """A tank needs a rate to be emptied at; reserves must leave something to use."""
    if v.tank_l is not None and spray.rate_l_ha is None:
        raise rd.fail("[vehicle] tank_l", "needs [spray] rate_l_ha (expected the application rate in L/ha)")
    if v.tank_l is not None and v.reserve_l >= v.tank_l:
        raise rd.fail("[vehicle] reserve_l", f"expected less than tank_l ({v.tank_l:g} L), got {v.reserve_l:g}")
    if v.flight_time_min is not None and v.reserve_min >= v.flight_time_min:
        raise rd.fail(
            "[vehicle] reserve_min",
            f"expected less than flight_time_min ({v.flight_time_min:g} min), got {v.reserve_min:g}",
        )


def _spray(rd: Reader, t: dict[str, Any]) -> SprayOutput:
    v = _values(rd, t, "vehicle.spray_output")
    if not t:
        return SprayOutput()
    given = [k for k in ("servo", "relay", "actuator") if k in t]
    if len(given) > 1:
        raise rd.fail("[vehicle] spray_output", f"expected one of servo, relay or actuator, got {' and '.join(given)}")
    if "relay" in t:
        return SprayOutput("relay", v["relay"])
    if "actuator" in t:
        return SprayOutput("actuator", v["actuator"])
    if "servo" not in t:
        raise rd.fail(key("vehicle.spray_output", "servo").where, "missing (expected a servo number, or relay = N)")
    return SprayOutput("servo", v["servo"], v["on_pwm"], v["off_pwm"])


def _obstacles(rd: Reader, raw: list[dict[str, Any]], from_files: list[ObstacleSpec]) -> tuple[ObstacleSpec, ...]:
    out: list[ObstacleSpec] = list(from_files)
    seen: set[str] = {o.name for o in out}
    for i, t in enumerate(raw):
        label = f"obstacles[{i}]."
        v = _values(rd, t, "obstacles", label)
        name = v["name"] or f"O{len(out) + 1}"
        if name in seen:
            raise rd.fail(f"{label}name", f"duplicate obstacle name {name!r}")
        seen.add(name)
        out.append(_obstacle(rd, label, name, v))
    return tuple(out)


def _obstacle(rd: Reader, label: str, name: str, v: dict[str, Any]) -> ObstacleSpec:
    """One ``[[obstacles]]`` table: a circle (center, radius), a polygon, or a line with a width."""
    given = [k for k in ("center", "polygon", "line") if v[k] is not None]
    if len(given) != 1:
        what = f"got {' and '.join(given)}" if given else "missing"
        raise rd.fail(
            f"{label}{given[1] if len(given) > 1 else 'center'}",
            f"{what} (expected exactly one of center = [x, y] with radius, polygon = [[x, y], ...], "
            "or line = [[x, y], ...] with width, in metres)",
        )
    kind = given[0]
    needs = {"center": "radius", "line": "width"}.get(kind)
    for k in ("radius", "width"):
        if k == needs and v[k] is None:
            raise rd.fail(f"{label}{k}", f"missing (expected {key('obstacles', k).expected}, with {kind})")
        if k != needs and v[k] is not None:
            raise rd.fail(f"{label}{k}", f"only goes with {'center' if k == 'radius' else 'line'}, not with {kind}")
    if kind == "center":
        return ObstacleSpec(name, v["center"], v["radius"])
    if kind == "line":
        return _line_obstacle(rd, f"{label}line", name, v["line"], v["width"])
    return _polygon_obstacle(rd, f"{label}polygon", name, v["polygon"])


def _line_obstacle(
    rd: Reader, where: str, name: str, pts: tuple[tuple[float, float], ...], width_m: float
) -> ObstacleSpec:
    """A line with a width: the strip ``width_m`` wide along it (flat ends, mitred bends)."""
    strip = LineString(pts).buffer(width_m / 2.0, cap_style="flat", join_style="mitre")
    if not isinstance(strip, Polygon) or strip.is_empty:
        raise rd.fail(where, "expected a line of non-zero length that does not cross itself")
    ring = tuple((float(x), float(y)) for x, y in list(strip.exterior.coords)[:-1])
    return _polygon_obstacle(rd, where, name, ring)


def _polygon_obstacle(rd: Reader, where: str, name: str, ring: tuple[tuple[float, float], ...]) -> ObstacleSpec:
    poly = Polygon(ring)
    if not poly.is_valid:
        raise rd.fail(where, f"not a simple polygon ({explain_validity(poly)}); expected vertices in order")
    if poly.area <= 0.0:
        raise rd.fail(where, "has zero area")
    c, r = enclosing_circle(ring)
    return ObstacleSpec(name, c, r, from_polygon=True, polygon=ring)


def _planner(rd: Reader, t: dict[str, Any]) -> PlannerSpec:
    v = _values(rd, t, "planner")
    w = _values(rd, v["weights"], "planner.weights")
    if w["length"] + w["overlap_skip"] <= 0.0:
        raise rd.fail("[planner] weights", "length + overlap_skip must be > 0")
    return PlannerSpec(ga=_ga(rd, v["ga"]), **_attrs(v, "planner"), **_attrs(w, "planner.weights"))


def _ga(rd: Reader, t: dict[str, Any]) -> GeneticSearch:
    v = _values(rd, t, "planner.ga")
    if v["elite"] >= v["population"]:
        raise rd.fail("[planner] ga.elite", f"expected fewer than population ({v['population']}), got {v['elite']!r}")
    return GeneticSearch(**v)
