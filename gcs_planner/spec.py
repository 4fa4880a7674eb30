"""Mission files (TOML, schema v1) -> validated, frozen spec objects and a planning problem."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon
from shapely.validation import explain_validity

from .core.objective import ArctanNormalization, Normalization, Objective, RelativeNormalization
from .core.obstacles import Zone
from .core.planner import METHODS, Problem
from .core.route import TURNING
from .core.search import ExactSearch, GeneticSearch, Search
from .core.vehicle import VehicleLimits
from .errors import InputError

__all__ = [
    "FieldSpec",
    "VehicleSpec",
    "MissionSection",
    "ObstacleSpec",
    "PlannerSpec",
    "MissionSpec",
    "load_mission",
    "parse_mission",
]


@dataclass(frozen=True, slots=True)
class FieldSpec:
    polygon: tuple[tuple[float, float], ...]
    pass_angle_deg: float
    margin_m: float | None  # None: the default, 2 r_z


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    spray_radius_m: float
    speed_m_s: float
    min_turn_radius_m: float
    safety_distance_m: float
    altitude_m: float
    max_lateral_accel_m_s2: float | None = None  # None: speed^2 / min_turn_radius
    max_accel_m_s2: float = 2.0

    def limits(self) -> VehicleLimits:
        """The limits every planning stage shares."""
        return VehicleLimits.from_cruise(
            self.speed_m_s, self.min_turn_radius_m, self.max_lateral_accel_m_s2, self.max_accel_m_s2
        )


@dataclass(frozen=True, slots=True)
class MissionSection:
    home: tuple[float, float] | None  # None: the first pass's start


@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    name: str
    center: tuple[float, float]
    radius_m: float


@dataclass(frozen=True, slots=True)
class PlannerSpec:
    method: str
    w_length: float
    w_overlap_skip: float
    search: str = "exact"
    normalization: str = "arctan"
    ga: GeneticSearch = GeneticSearch()
    turning: str = "auto"

    def strategy(self, name: str | None = None) -> Search:
        """The side-choice search named ``name`` (default: the file's ``search``)."""
        return self.ga if (name or self.search) == "ga" else ExactSearch()


@dataclass(frozen=True, slots=True)
class MissionSpec:
    """A whole mission file, validated. ``source`` names the file in error messages."""

    source: str
    field: FieldSpec
    vehicle: VehicleSpec
    obstacles: tuple[ObstacleSpec, ...]
    planner: PlannerSpec
    mission: MissionSection = MissionSection(None)

    @property
    def margin_m(self) -> float:
        m = self.field.margin_m
        return 2.0 * self.vehicle.limits().turn_radius_m if m is None else m

    def zones(self) -> tuple[Zone, ...]:
        """Obstacle zones: radius r = r_d + r_1 (the vehicle's safety distance)."""
        r1 = self.vehicle.safety_distance_m
        return tuple(Zone(o.name, o.center, o.radius_m + r1) for o in self.obstacles)

    def problem(self, method: str | None = None) -> Problem:
        """The pure planning problem this file describes."""
        if method is not None and method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        return Problem(
            field=Polygon(self.field.polygon),
            pass_angle_rad=math.radians(self.field.pass_angle_deg),
            spray_radius_m=self.vehicle.spray_radius_m,
            turn_radius_m=self.vehicle.limits().turn_radius_m,
            zones=self.zones(),
            margin_m=self.margin_m,
            objective=Objective(
                self.planner.w_length, self.planner.w_overlap_skip, NORMALIZATIONS[self.planner.normalization]
            ),
        )


SEARCHES = ("exact", "ga")
NORMALIZATIONS: dict[str, Normalization] = {"arctan": ArctanNormalization(), "relative": RelativeNormalization()}

# Every key the schema knows, per table; anything else is a typo and is refused.
_KEYS = {
    "": {"field", "vehicle", "obstacles", "planner", "mission", "schema"},
    "mission": {"home"},
    "field": {"polygon", "pass_angle_deg", "margin"},
    "vehicle": {
        "spray_radius",
        "speed",
        "min_turn_radius",
        "safety_distance",
        "altitude",
        "max_lateral_accel",
        "max_accel",
    },
    "obstacles": {"name", "center", "radius"},
    "planner": {"method", "weights", "search", "normalization", "ga", "turning"},
    "planner.weights": {"length", "overlap_skip"},
    "planner.ga": {"population", "generations", "crossover", "mutation", "seed", "elite"},
}


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, problem: str) -> InputError:
        return InputError(self.source, key, problem)

    def table(self, data: dict[str, Any], name: str, key: str, required: bool = True) -> dict[str, Any]:
        if name not in data:
            if required:
                raise self.fail(key, "missing table")
            return {}
        value = data[name]
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {_kind(value)}")
        return value

    def known(self, data: dict[str, Any], schema: str, key: str) -> None:
        extra = sorted(set(data) - _KEYS[schema])
        if extra:
            allowed = ", ".join(sorted(_KEYS[schema]))
            raise self.fail(f"{key}{extra[0]}" if key else extra[0], f"unknown key (expected one of: {allowed})")

    def number(
        self,
        data: dict[str, Any],
        name: str,
        key: str,
        *,
        default: float | None = None,
        minimum: float | None = None,
        positive: bool = False,
    ) -> float:
        if name not in data:
            if default is None:
                raise self.fail(key, "missing (expected a number)")
            return default
        value = data[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(key, f"expected a number > 0, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(key, f"expected a number >= {minimum:g}, got {value!r}")
        return float(value)

    def point(self, value: Any, key: str) -> tuple[float, float]:
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in value)
        )
        if not ok:
            raise self.fail(key, f"expected [x, y] in metres, got {value!r}")
        return float(value[0]), float(value[1])


def _kind(value: Any) -> str:
    return {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )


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
    return parse_mission(data, source)


def parse_mission(data: dict[str, Any], source: str = "<mission>") -> MissionSpec:
    """Validate already-parsed TOML data (see the README for every key)."""
    rd = _Reader(source)
    rd.known(data, "", "")
    schema = data.get("schema", 1)
    if schema != 1:
        raise rd.fail("schema", f"unsupported schema version {schema!r} (expected 1)")
    field = _field(rd, rd.table(data, "field", "[field]"))
    vehicle = _vehicle(rd, rd.table(data, "vehicle", "[vehicle]"))
    obstacles = _obstacles(rd, data.get("obstacles", []))
    planner = _planner(rd, rd.table(data, "planner", "[planner]", required=False))
    mission = _mission(rd, rd.table(data, "mission", "[mission]", required=False))
    return MissionSpec(source, field, vehicle, obstacles, planner, mission)


def _mission(rd: _Reader, t: dict[str, Any]) -> MissionSection:
    rd.known(t, "mission", "[mission] ")
    home = rd.point(t["home"], "[mission] home") if "home" in t else None
    return MissionSection(home)


def _field(rd: _Reader, t: dict[str, Any]) -> FieldSpec:
    rd.known(t, "field", "[field] ")
    if "polygon" not in t:
        raise rd.fail("[field] polygon", "missing (expected [[x, y], ...] in local metres, at least 3 points)")
    raw = t["polygon"]
    if not isinstance(raw, list) or len(raw) < 3:
        raise rd.fail("[field] polygon", f"expected [[x, y], ...] with at least 3 points, got {raw!r}")
    pts = tuple(rd.point(p, f"[field] polygon[{i}]") for i, p in enumerate(raw))
    if pts[0] == pts[-1]:
        pts = pts[:-1]
    poly = Polygon(pts)
    if not poly.is_valid:
        raise rd.fail(
            "[field] polygon",
            f"not a simple polygon ({explain_validity(poly)}); expected non-self-intersecting vertices in order",
        )
    if poly.area <= 0.0:
        raise rd.fail("[field] polygon", "has zero area")
    angle = rd.number(t, "pass_angle_deg", "[field] pass_angle_deg", default=90.0)
    margin = rd.number(t, "margin", "[field] margin", minimum=0.0) if "margin" in t else None
    return FieldSpec(pts, angle, margin)


def _vehicle(rd: _Reader, t: dict[str, Any]) -> VehicleSpec:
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
    )


def _obstacles(rd: _Reader, raw: Any) -> tuple[ObstacleSpec, ...]:
    if not isinstance(raw, list):
        raise rd.fail("[[obstacles]]", f"expected an array of tables, got {_kind(raw)}")
    out: list[ObstacleSpec] = []
    seen: set[str] = set()
    for i, t in enumerate(raw):
        key = f"obstacles[{i}]"
        if not isinstance(t, dict):
            raise rd.fail(key, f"expected a table, got {_kind(t)}")
        rd.known(t, "obstacles", f"{key}.")
        name = t.get("name", f"O{i + 1}")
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


def _planner(rd: _Reader, t: dict[str, Any]) -> PlannerSpec:
    rd.known(t, "planner", "[planner] ")
    method = t.get("method", "improved")
    if method not in METHODS:
        raise rd.fail("[planner] method", f"expected one of {', '.join(METHODS)}, got {method!r}")
    weights = rd.table(t, "weights", "[planner] weights", required=False)
    rd.known(weights, "planner.weights", "[planner] weights.")
    wl = rd.number(weights, "length", "[planner] weights.length", default=0.5, minimum=0.0)
    ws = rd.number(weights, "overlap_skip", "[planner] weights.overlap_skip", default=0.5, minimum=0.0)
    if wl + ws <= 0.0:
        raise rd.fail("[planner] weights", "length + overlap_skip must be > 0")
    search = t.get("search", "exact")
    if search not in SEARCHES:
        raise rd.fail("[planner] search", f"expected one of {', '.join(SEARCHES)}, got {search!r}")
    norm = t.get("normalization", "arctan")
    if norm not in NORMALIZATIONS:
        raise rd.fail("[planner] normalization", f"expected one of {', '.join(NORMALIZATIONS)}, got {norm!r}")
    turning = t.get("turning", "auto")
    if turning not in TURNING:
        raise rd.fail("[planner] turning", f"expected one of {', '.join(TURNING)}, got {turning!r}")
    ga = _ga(rd, rd.table(t, "ga", "[planner] ga", required=False))
    return PlannerSpec(method, wl, ws, search, norm, ga, turning)


def _ga(rd: _Reader, t: dict[str, Any]) -> GeneticSearch:
    rd.known(t, "planner.ga", "[planner] ga.")
    d = GeneticSearch()

    def whole(name: str, default: int, minimum: int) -> int:
        value = t.get(name, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise rd.fail(f"[planner] ga.{name}", f"expected a whole number >= {minimum}, got {value!r}")
        return value

    def fraction(name: str, default: float) -> float:
        value = rd.number(t, name, f"[planner] ga.{name}", default=default, minimum=0.0)
        if value > 1.0:
            raise rd.fail(f"[planner] ga.{name}", f"expected a probability within [0, 1], got {value!r}")
        return value

    population = whole("population", d.population, 2)
    elite = whole("elite", d.elite, 0)
    if elite >= population:
        raise rd.fail("[planner] ga.elite", f"expected fewer than population ({population}), got {elite!r}")
    return GeneticSearch(
        population=population,
        generations=whole("generations", d.generations, 0),
        crossover=fraction("crossover", d.crossover),
        mutation=fraction("mutation", d.mutation),
        seed=whole("seed", d.seed, 0),
        elite=elite,
    )
