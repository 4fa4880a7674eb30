"""Mission files (TOML, schema 1) -> a validated MissionSpec; every key is documented in the README."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from ..core.planner import METHODS
from ..core.route import TURNING
from ..core.search import GeneticSearch
from ..errors import InputError
from ..formats.field_files import GeoField, load_geojson_field, load_kml_field
from ..geo import LocalFrame
from ..mission.convert import SprayOutput
from ..mission.profiles import PROFILES
from .model import (
    NORMALIZATIONS,
    SEARCHES,
    FieldSpec,
    MissionSection,
    MissionSpec,
    ObstacleSpec,
    PlannerSpec,
    VehicleSpec,
    enclosing_circle,
)
from .reader import Reader, kind_of

__all__ = ["load_mission", "parse_mission"]

_LIMITS = ("mission_capacity", "fence_capacity", "max_fence_circles", "max_fence_vertices", "rally_capacity")

KEYS = {
    "": {"field", "vehicle", "obstacles", "planner", "mission", "schema"},
    "mission": {
        "home",
        "origin",
        "autopilot",
        "chord_tolerance_m",
        "min_waypoint_spacing_m",
        "arc_mode",
        "end",
        *_LIMITS,
    },
    "mission.origin": {"lat", "lon", "alt"},
    "field": {"polygon", "geojson", "kml", "pass_angle_deg", "margin"},
    "vehicle": {
        "spray_radius",
        "speed",
        "min_turn_radius",
        "safety_distance",
        "altitude",
        "max_lateral_accel",
        "max_accel",
        "tracking_margin_m",
        "max_altitude",
        "spray_output",
    },
    "vehicle.spray_output": {"servo", "on_pwm", "off_pwm", "relay"},
    "obstacles": {"name", "center", "radius"},
    "planner": {"method", "weights", "search", "normalization", "ga", "turning", "spray_control"},
    "planner.weights": {"length", "overlap_skip"},
    "planner.ga": {"population", "generations", "crossover", "mutation", "seed", "elite"},
}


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
    return parse_mission(data, source, Path(path).parent)


def parse_mission(data: dict[str, Any], source: str = "<mission>", folder: Path | None = None) -> MissionSpec:
    """Validate already-parsed TOML data; field files are looked up relative to ``folder``."""
    rd = Reader(source, KEYS)
    rd.known(data, "", "")
    schema = data.get("schema", 1)
    if schema != 1:
        raise rd.fail("schema", f"unsupported schema version {schema!r} (expected 1)")
    mission = _mission(rd, rd.table(data, "mission", "[mission]", required=False))
    vehicle = _vehicle(rd, rd.table(data, "vehicle", "[vehicle]"))
    field, geo_obstacles, mission = _field(rd, rd.table(data, "field", "[field]"), mission, folder or Path("."))
    obstacles = _obstacles(rd, data.get("obstacles", []), geo_obstacles)
    planner = _planner(rd, rd.table(data, "planner", "[planner]", required=False))
    if mission.autopilot == "px4" and vehicle.spray.kind == "sprayer":
        raise rd.fail(
            "[vehicle] spray_output", "PX4 has no DO_SPRAYER: give { servo = N, on_pwm, off_pwm } or { relay = N }"
        )
    return MissionSpec(source, field, vehicle, obstacles, planner, mission)


def _mission(rd: Reader, t: dict[str, Any]) -> MissionSection:
    rd.known(t, "mission", "[mission] ")
    home = rd.point(t["home"], "[mission] home") if "home" in t else None
    origin = None
    if "origin" in t:
        o = rd.table(t, "origin", "[mission] origin")
        rd.known(o, "mission.origin", "[mission] origin.")
        lat = rd.number(o, "lat", "[mission] origin.lat")
        lon = rd.number(o, "lon", "[mission] origin.lon")
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise rd.fail(
                "[mission] origin", f"expected lat within [-90, 90] and lon within [-180, 180], got {lat}, {lon}"
            )
        origin = (lat, lon, rd.number(o, "alt", "[mission] origin.alt", default=0.0))
    limits = {k: rd.whole(t, k, f"[mission] {k}", None, 1) for k in _LIMITS if k in t}
    return MissionSection(
        home=home,
        origin=origin,
        autopilot=rd.choice(t, "autopilot", "[mission] autopilot", tuple(PROFILES), "ardupilot"),
        chord_tolerance_m=rd.number(t, "chord_tolerance_m", "[mission] chord_tolerance_m", default=0.1, positive=True),
        min_waypoint_spacing_m=rd.number(
            t, "min_waypoint_spacing_m", "[mission] min_waypoint_spacing_m", default=0.3, minimum=0.0
        ),
        arc_mode=rd.choice(t, "arc_mode", "[mission] arc_mode", ("waypoints", "arc"), "waypoints"),
        end=rd.choice(t, "end", "[mission] end", ("rtl", "land"), "rtl"),
        limits=limits,
    )


def _local_polygon(rd: Reader, raw: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(raw, list) or len(raw) < 3:
        raise rd.fail("[field] polygon", f"expected [[x, y], ...] with at least 3 points, got {raw!r}")
    pts = tuple(rd.point(p, f"[field] polygon[{i}]") for i, p in enumerate(raw))
    return pts[:-1] if pts[0] == pts[-1] else pts


def _field(
    rd: Reader, t: dict[str, Any], mission: MissionSection, folder: Path
) -> tuple[FieldSpec, list[ObstacleSpec], MissionSection]:
    rd.known(t, "field", "[field] ")
    given = [k for k in ("polygon", "geojson", "kml") if k in t]
    if len(given) != 1:
        raise rd.fail(
            "[field]",
            "expected exactly one of polygon (local metres), geojson or kml (a file), "
            f"got {', '.join(given) or 'none'}",
        )
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()
    obstacles: list[ObstacleSpec] = []
    parts = 1
    if given[0] == "polygon":
        pts = _local_polygon(rd, t["polygon"])
    else:
        geo, mission = _geo_field(rd, given[0], t[given[0]], mission, folder)
        frame = LocalFrame(*mission.origin)  # type: ignore[misc]
        part = max(geo.parts, key=lambda p: Polygon(p.exterior).area)
        parts = len(geo.parts)
        pts = tuple(map(tuple, frame.to_local(np.array(part.exterior[:-1]))))
        holes = tuple(tuple(map(tuple, frame.to_local(np.array(h[:-1])))) for h in part.holes)
        for o in geo.obstacles:
            if o.point is not None and o.radius_m is not None:
                ((x, y),) = frame.to_local(np.array([o.point]))
                obstacles.append(ObstacleSpec(o.name, (float(x), float(y)), o.radius_m))
            elif o.outline is not None:
                ring = tuple(map(tuple, frame.to_local(np.array(o.outline))))
                c, r = enclosing_circle(ring)
                obstacles.append(ObstacleSpec(o.name, c, r, from_polygon=True))
    poly = Polygon(pts)
    if not poly.is_valid:
        raise rd.fail(
            "[field] " + given[0],
            f"not a simple polygon ({explain_validity(poly)}); expected non-self-intersecting vertices in order",
        )
    if poly.area <= 0.0:
        raise rd.fail("[field] " + given[0], "has zero area")
    if parts > 1:
        raise rd.fail("[field] " + given[0], f"a MultiPolygon of {parts} parts: plan each part as its own mission")
    angle = rd.number(t, "pass_angle_deg", "[field] pass_angle_deg", default=90.0)
    margin = rd.number(t, "margin", "[field] margin", minimum=0.0) if "margin" in t else None
    return FieldSpec(pts, angle, margin, holes, parts), obstacles, mission


def _geo_field(
    rd: Reader, kind: str, name: Any, mission: MissionSection, folder: Path
) -> tuple[GeoField, MissionSection]:
    if not isinstance(name, str) or not name:
        raise rd.fail(f"[field] {kind}", f"expected a file name, got {name!r}")
    path = (folder / name) if not Path(name).is_absolute() else Path(name)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise rd.fail(f"[field] {kind}", f"cannot read {path} ({getattr(exc, 'strerror', None) or exc})") from None
    geo = (load_geojson_field if kind == "geojson" else load_kml_field)(text, str(path))
    if mission.origin is None:  # default origin: the field's first vertex, at sea level
        lat, lon = geo.parts[0].exterior[0]
        mission = MissionSection(
            **{**{f: getattr(mission, f) for f in mission.__dataclass_fields__}, "origin": (lat, lon, 0.0)}
        )
    return geo, mission


def _vehicle(rd: Reader, t: dict[str, Any]) -> VehicleSpec:
    rd.known(t, "vehicle", "[vehicle] ")
    return VehicleSpec(
        spray_radius_m=rd.number(t, "spray_radius", "[vehicle] spray_radius", positive=True),
        speed_m_s=rd.number(t, "speed", "[vehicle] speed", positive=True),
        min_turn_radius_m=rd.number(t, "min_turn_radius", "[vehicle] min_turn_radius", positive=True),
        safety_distance_m=rd.number(t, "safety_distance", "[vehicle] safety_distance", default=0.0, minimum=0.0),
        altitude_m=rd.number(t, "altitude", "[vehicle] altitude", default=3.0, positive=True),
        max_lateral_accel_m_s2=(
            rd.number(t, "max_lateral_accel", "[vehicle] max_lateral_accel", positive=True)
            if "max_lateral_accel" in t
            else None
        ),
        max_accel_m_s2=rd.number(t, "max_accel", "[vehicle] max_accel", default=2.0, positive=True),
        tracking_margin_m=rd.number(t, "tracking_margin_m", "[vehicle] tracking_margin_m", default=0.5, minimum=0.0),
        max_altitude_m=rd.number(t, "max_altitude", "[vehicle] max_altitude", default=30.0, positive=True),
        spray=_spray(rd, rd.table(t, "spray_output", "[vehicle] spray_output", required=False)),
        pump_latency_s=rd.number(t, "pump_latency_s", "[vehicle] pump_latency_s", default=0.3, minimum=0.0),
        min_spray_segment_m=rd.number(
            t, "min_spray_segment_m", "[vehicle] min_spray_segment_m", default=1.0, minimum=0.0
        ),
    )


def _spray(rd: Reader, t: dict[str, Any]) -> SprayOutput:
    rd.known(t, "vehicle.spray_output", "[vehicle] spray_output.")
    if not t:
        return SprayOutput()
    if "servo" in t and "relay" in t:
        raise rd.fail("[vehicle] spray_output", "expected either servo or relay, not both")
    if "relay" in t:
        return SprayOutput("relay", rd.whole(t, "relay", "[vehicle] spray_output.relay", None, 0))
    servo = rd.whole(t, "servo", "[vehicle] spray_output.servo", None, 1)
    on = rd.whole(t, "on_pwm", "[vehicle] spray_output.on_pwm", 1900, 800)
    off = rd.whole(t, "off_pwm", "[vehicle] spray_output.off_pwm", 1100, 800)
    if max(on, off) > 2200:
        raise rd.fail("[vehicle] spray_output", f"expected PWM values within [800, 2200], got {on}, {off}")
    return SprayOutput("servo", servo, on, off)


def _obstacles(rd: Reader, raw: Any, from_files: list[ObstacleSpec]) -> tuple[ObstacleSpec, ...]:
    if not isinstance(raw, list):
        raise rd.fail("[[obstacles]]", f"expected an array of tables, got {kind_of(raw)}")
    out: list[ObstacleSpec] = list(from_files)
    seen: set[str] = {o.name for o in out}
    for i, t in enumerate(raw):
        key = f"obstacles[{i}]"
        if not isinstance(t, dict):
            raise rd.fail(key, f"expected a table, got {kind_of(t)}")
        rd.known(t, "obstacles", f"{key}.")
        name = t.get("name", f"O{len(out) + 1}")
        if not isinstance(name, str) or not name:
            raise rd.fail(f"{key}.name", f"expected a non-empty string, got {name!r}")
        if name in seen:
            raise rd.fail(f"{key}.name", f"duplicate obstacle name {name!r}")
        seen.add(name)
        if "center" not in t:
            raise rd.fail(f"{key}.center", "missing (expected [x, y] in metres)")
        center = rd.point(t["center"], f"{key}.center")
        radius = rd.number(t, "radius", f"{key}.radius", positive=True)
        out.append(ObstacleSpec(name, center, radius))
    return tuple(out)


def _planner(rd: Reader, t: dict[str, Any]) -> PlannerSpec:
    rd.known(t, "planner", "[planner] ")
    weights = rd.table(t, "weights", "[planner] weights", required=False)
    rd.known(weights, "planner.weights", "[planner] weights.")
    wl = rd.number(weights, "length", "[planner] weights.length", default=0.5, minimum=0.0)
    ws = rd.number(weights, "overlap_skip", "[planner] weights.overlap_skip", default=0.5, minimum=0.0)
    if wl + ws <= 0.0:
        raise rd.fail("[planner] weights", "length + overlap_skip must be > 0")
    return PlannerSpec(
        method=rd.choice(t, "method", "[planner] method", METHODS, "improved"),
        w_length=wl,
        w_overlap_skip=ws,
        search=rd.choice(t, "search", "[planner] search", SEARCHES, "exact"),
        normalization=rd.choice(t, "normalization", "[planner] normalization", tuple(NORMALIZATIONS), "arctan"),
        ga=_ga(rd, rd.table(t, "ga", "[planner] ga", required=False)),
        turning=rd.choice(t, "turning", "[planner] turning", TURNING, "auto"),
        spray_control=rd.choice(t, "spray_control", "[planner] spray_control", ("pass", "section"), "section"),
    )


def _ga(rd: Reader, t: dict[str, Any]) -> GeneticSearch:
    rd.known(t, "planner.ga", "[planner] ga.")
    d = GeneticSearch()

    def fraction(name: str, default: float) -> float:
        value = rd.number(t, name, f"[planner] ga.{name}", default=default, minimum=0.0)
        if value > 1.0:
            raise rd.fail(f"[planner] ga.{name}", f"expected a probability within [0, 1], got {value!r}")
        return value

    population = rd.whole(t, "population", "[planner] ga.population", d.population, 2)
    elite = rd.whole(t, "elite", "[planner] ga.elite", d.elite, 0)
    if elite >= population:
        raise rd.fail("[planner] ga.elite", f"expected fewer than population ({population}), got {elite!r}")
    return GeneticSearch(
        population=population,
        generations=rd.whole(t, "generations", "[planner] ga.generations", d.generations, 0),
        crossover=fraction("crossover", d.crossover),
        mutation=fraction("mutation", d.mutation),
        seed=rd.whole(t, "seed", "[planner] ga.seed", d.seed, 0),
        elite=elite,
    )
