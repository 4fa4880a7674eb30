"""The mission-file schema, declared once: every key with its type, unit, bounds, default and doc.

The parser reads keys through these rows, the unknown-key message lists them, the spec
dataclasses take their defaults from them and the README's key reference is generated from them
(``python -m gcs_planner.spec.schema``; a test keeps the README in step). Adding a key is one row
here (plus the spec field it fills, named by ``attr``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from ..core.headland import HeadlandOrder
from ..core.modes import (
    AltitudeFrame,
    ArcMode,
    Autopilot,
    Method,
    MissionEnd,
    Normalization,
    SearchName,
    SprayMode,
    Turning,
)
from ..core.search import GeneticSearch
from ..mission.convert import SprayOutput
from ..mission.fence import FENCE_TOLERANCE_M

__all__ = ["Kind", "KeySpec", "REQUIRED", "KEYS", "key", "keys_of", "default", "sections", "reference_table"]


class Kind(StrEnum):
    """What a key's value is, as the parser reads it."""

    NUMBER = "number"  # a finite int or float
    WHOLE = "whole"  # an integer
    ANGLE = "angle"  # a number within the bounds, or the string "auto"
    CHOICE = "choice"  # one of ``choices``
    STRING = "string"  # a non-empty string
    POINT = "point"  # [x, y] in local metres
    PLACE = "place"  # [x, y] in local metres, or { lat, lon } in degrees (a table in ``<section>.<name>``)
    POLYGON = "polygon"  # [[x, y], ...], at least 3 vertices
    POLYGONS = "polygons"  # [[[x, y], ...], ...]: a list of polygons
    LINE = "line"  # [[x, y], ...], at least 2 points
    FILE = "file"  # a file name, relative to the mission file
    TABLE = "table"  # a sub-table, its keys in the section ``<section>.<name>``
    TABLES = "tables"  # an array of tables, its keys in the section ``<name>``


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()  # the default of a key that must be given

_G, _S = GeneticSearch(), SprayOutput()  # the defaults their own classes declare
MAX_COORD_M = 2.0e7  # half the Earth's circumference: no local coordinate can be further


@dataclass(frozen=True, slots=True)
class KeySpec:
    """One mission-file key.

    ``low``/``high`` are hard bounds (outside: exit 2), ``low_open`` excludes ``low`` itself;
    ``warn_low``/``warn_high`` bound the plausible range (outside: a warning, ``warn_hint`` says
    what was probably meant). ``default`` is REQUIRED, None (absent; ``default_doc`` says what is
    used then), or the value. ``attr`` names the spec field the value fills.
    """

    section: str
    name: str
    kind: Kind
    doc: str
    unit: str = ""
    default: Any = None
    default_doc: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    warn_low: float | None = None
    warn_high: float | None = None
    warn_hint: str = ""
    choices: tuple[str, ...] = ()
    attr: str = ""

    @property
    def where(self) -> str:
        """How messages name the key: ``[vehicle] speed``, ``[planner] ga.seed``, ``obstacles[].radius``."""
        head, _, rest = self.section.partition(".")
        if not head:
            return self.name
        if head == "obstacles":
            return f"obstacles[].{self.name}"
        return f"[{head}] " + (f"{rest}.{self.name}" if rest else self.name)

    @property
    def expected(self) -> str:
        """The expected form, for error messages and the README."""
        if self.kind is Kind.ANGLE:
            number = KeySpec(self.section, self.name, Kind.NUMBER, self.doc, self.unit, low=self.low, high=self.high)
            return f'{number.expected} or "auto"'
        if self.kind in (Kind.NUMBER, Kind.WHOLE):
            what = "a number" if self.kind is Kind.NUMBER else "a whole number"
            fmt = ",.0f" if self.kind is Kind.WHOLE else "g"
            lo = "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:{fmt}}"
            hi = "" if self.high is None else f"<= {self.high:{fmt}}"
            bounds = " and ".join(b for b in (lo, hi) if b)
            return f"{what} {bounds}".strip() + (f" ({self.unit})" if self.unit else "")
        return {
            Kind.CHOICE: "one of " + ", ".join(self.choices),
            Kind.STRING: "a non-empty string",
            Kind.POINT: "[x, y] in metres",
            Kind.PLACE: "[x, y] in metres, or { lat, lon } in degrees (needs [mission] origin)",
            Kind.POLYGON: "[[x, y], ...] in metres, >= 3 distinct vertices, closed or not",
            Kind.POLYGONS: "[[[x, y], ...], ...] in metres, each >= 3 distinct vertices, closed or not",
            Kind.LINE: "[[x, y], ...] in metres, >= 2 points",
            Kind.FILE: "a file name",
            Kind.TABLE: "a table",
            Kind.TABLES: "an array of tables",
        }[self.kind]


def _choice(section: str, name: str, enum: type[StrEnum], default: str, doc: str) -> KeySpec:
    return KeySpec(section, name, Kind.CHOICE, doc, default=default, choices=tuple(enum), attr=name)


_KMH = "given in km/h? speed is in m/s"
_CAP = "the autopilot profile's"

KEYS: tuple[KeySpec, ...] = (
    KeySpec("", "schema", Kind.WHOLE, "schema version; only 1 exists", default=1, low=1, high=1),
    KeySpec("", "field", Kind.TABLE, "the field", default=REQUIRED),
    KeySpec("", "vehicle", Kind.TABLE, "the aircraft and its sprayer", default=REQUIRED),
    KeySpec("", "obstacles", Kind.TABLES, "obstacles, any number ([[obstacles]])", default_doc="none"),
    KeySpec("", "planner", Kind.TABLE, "how the route is planned", default_doc="all defaults"),
    KeySpec("", "mission", Kind.TABLE, "the MAVLink mission", default_doc="all defaults (no mission files)"),
    KeySpec("", "spray", Kind.TABLE, "the application: litres per hectare", default_doc="none (no litres reported)"),
    # [field]
    KeySpec(
        "field",
        "polygon",
        Kind.POLYGON,
        "the field in local ENU metres (a simple polygon)",
        "m",
        default_doc="one of polygon, geojson, kml is required",
    ),
    KeySpec("field", "geojson", Kind.FILE, "the field in lat/lon: a GeoJSON file", default_doc="see polygon"),
    KeySpec("field", "kml", Kind.FILE, "the field in lat/lon: a KML file", default_doc="see polygon"),
    KeySpec(
        "field",
        "holes",
        Kind.POLYGONS,
        "no-fly / no-spray areas inside the field (ponds, buildings), local metres; added to a file's holes",
        "m",
        default_doc="none",
    ),
    KeySpec(
        "field",
        "pass_angle_deg",
        Kind.ANGLE,
        'pass direction, counter-clockwise from +x (east); "auto": the angle with the least estimated flight time',
        "deg",
        default=90.0,
        low=-360,
        high=360,
        attr="pass_angle_deg",
    ),
    KeySpec(
        "field",
        "headland_passes",
        Kind.WHOLE,
        "sprayed rounds along the field's edge (r_p, 3 r_p, ... inside it, corners at the turn radius)",
        default=0,
        low=0,
        high=20,
        attr="headland_passes",
    ),
    _choice(
        "field", "headland_order", HeadlandOrder, HeadlandOrder.LAST, "fly the headland before or after the passes"
    ),
    KeySpec(
        "field",
        "margin",
        Kind.NUMBER,
        "how far the flight area extends beyond the field",
        "m",
        default_doc="2 x the turn radius",
        low=0,
        high=1000,
        attr="margin_m",
    ),
    # [vehicle]
    KeySpec(
        "vehicle",
        "spray_radius",
        Kind.NUMBER,
        "r_p, half the swath width",
        "m",
        default=REQUIRED,
        low=0,
        low_open=True,
        high=100,
        attr="spray_radius_m",
    ),
    KeySpec(
        "vehicle",
        "swath_overlap_pct",
        Kind.NUMBER,
        "neighbouring swaths overlap by this share: passes 2 r_p (1 - overlap) apart, each still 2 r_p wide",
        "%",
        default=0.0,
        low=0,
        high=50,
        attr="swath_overlap_pct",
    ),
    KeySpec(
        "vehicle",
        "speed",
        Kind.NUMBER,
        "v, cruise speed",
        "m/s",
        default=REQUIRED,
        low=0.1,
        high=100,
        warn_high=15,
        warn_hint=_KMH,
        attr="speed_m_s",
    ),
    KeySpec(
        "vehicle",
        "min_turn_radius",
        Kind.NUMBER,
        "r_z, the tightest turn at speed v",
        "m",
        default=REQUIRED,
        low=0,
        low_open=True,
        high=1000,
        attr="min_turn_radius_m",
    ),
    KeySpec(
        "vehicle",
        "safety_distance",
        Kind.NUMBER,
        "r_1, added to every obstacle's radius",
        "m",
        default=0.0,
        low=0,
        high=1000,
        attr="safety_distance_m",
    ),
    KeySpec(
        "vehicle",
        "altitude",
        Kind.NUMBER,
        "spraying altitude above home",
        "m",
        default=3.0,
        low=0,
        low_open=True,
        high=1000,
        attr="altitude_m",
    ),
    KeySpec(
        "vehicle",
        "max_lateral_accel",
        Kind.NUMBER,
        "the turn radius at speed v' is v'^2 / this",
        "m/s^2",
        default_doc="speed^2 / min_turn_radius",
        low=0,
        low_open=True,
        high=100,
        attr="max_lateral_accel_m_s2",
    ),
    KeySpec(
        "vehicle",
        "max_accel",
        Kind.NUMBER,
        "along the track, for the time lost at speed changes",
        "m/s^2",
        default=2.0,
        low=0,
        low_open=True,
        high=100,
        attr="max_accel_m_s2",
    ),
    KeySpec(
        "vehicle",
        "min_speed",
        Kind.NUMBER,
        "slowest commanded speed: a turn that would need less is flown at cruise speed instead",
        "m/s",
        default=1.0,
        low=0,
        low_open=True,
        high=100,
        attr="min_speed_m_s",
    ),
    KeySpec(
        "vehicle",
        "tracking_margin_m",
        Kind.NUMBER,
        "added to every zone for the autopilot's tracking error",
        "m",
        default=0.5,
        low=0,
        high=100,
        attr="tracking_margin_m",
    ),
    KeySpec(
        "vehicle",
        "corner_allowance_m",
        Kind.NUMBER,
        "added to every zone for the autopilot's corner rounding (ArduCopter flies a few cm inside waypoint arcs)",
        "m",
        default=0.1,
        low=0,
        high=10,
        attr="corner_allowance_m",
    ),
    KeySpec(
        "vehicle",
        "max_altitude",
        Kind.NUMBER,
        "validate flags waypoints higher above home",
        "m",
        default=30.0,
        low=0,
        low_open=True,
        high=10000,
        attr="max_altitude_m",
    ),
    KeySpec(
        "vehicle",
        "spray_output",
        Kind.TABLE,
        "how the pump is switched: { servo, on_pwm, off_pwm }, { relay } or, for PX4, { actuator }",
        default_doc="DO_SPRAYER",
    ),
    KeySpec(
        "vehicle",
        "pump_latency_s",
        Kind.NUMBER,
        "from a pump command to spray on the ground",
        "s",
        default=0.3,
        low=0,
        high=10,
        attr="pump_latency_s",
    ),
    KeySpec(
        "vehicle",
        "min_spray_segment_m",
        Kind.NUMBER,
        "off-gaps shorter than this are sprayed through",
        "m",
        default=1.0,
        low=0,
        high=1000,
        attr="min_spray_segment_m",
    ),
    KeySpec(
        "vehicle.spray_output",
        "servo",
        Kind.WHOLE,
        "servo output number",
        default_doc="required with on_pwm",
        low=1,
        high=32,
    ),
    KeySpec(
        "vehicle.spray_output",
        "on_pwm",
        Kind.WHOLE,
        "PWM with the pump on",
        "us",
        default=_S.on_pwm,
        low=800,
        high=2200,
    ),
    KeySpec(
        "vehicle.spray_output",
        "off_pwm",
        Kind.WHOLE,
        "PWM with the pump off",
        "us",
        default=_S.off_pwm,
        low=800,
        high=2200,
    ),
    KeySpec(
        "vehicle.spray_output",
        "relay",
        Kind.WHOLE,
        "relay number (instead of a servo)",
        default_doc="none",
        low=0,
        high=15,
    ),
    KeySpec(
        "vehicle.spray_output",
        "actuator",
        Kind.WHOLE,
        "PX4 actuator 1-4 of set 0 (MAV_CMD_DO_SET_ACTUATOR: +1 on, -1 off; actuators 5-6 get 0)",
        default_doc="none",
        low=1,
        high=4,
    ),
    KeySpec(
        "vehicle",
        "tank_l",
        Kind.NUMBER,
        "spray tank volume; with it the job is split into sorties (needs [spray] rate_l_ha)",
        "L",
        default_doc="no tank limit",
        low=0,
        low_open=True,
        high=1000,
        attr="tank_l",
    ),
    KeySpec(
        "vehicle",
        "flight_time_min",
        Kind.NUMBER,
        "endurance per battery; with it the job is split into sorties",
        "min",
        default_doc="no endurance limit",
        low=0,
        low_open=True,
        high=600,
        warn_low=1,
        warn_hint="given in hours? flight_time_min is minutes",
        attr="flight_time_min",
    ),
    KeySpec(
        "vehicle",
        "reserve_l",
        Kind.NUMBER,
        "litres left in the tank at the end of each sortie (< tank_l)",
        "L",
        default=0.0,
        low=0,
        high=1000,
        attr="reserve_l",
    ),
    KeySpec(
        "vehicle",
        "reserve_min",
        Kind.NUMBER,
        "flight time left at the end of each sortie (< flight_time_min)",
        "min",
        default=0.0,
        low=0,
        high=600,
        attr="reserve_min",
    ),
    # [[obstacles]]
    KeySpec("obstacles", "name", Kind.STRING, "unique name", default_doc="O1, O2, ..."),
    KeySpec(
        "obstacles",
        "center",
        Kind.POINT,
        "centre [x, y] of a round obstacle (with radius)",
        "m",
        default_doc="required unless polygon or line is given",
    ),
    KeySpec(
        "obstacles",
        "radius",
        Kind.NUMBER,
        "r_d; the zone radius adds safety_distance and tracking_margin_m",
        "m",
        default_doc="required with center",
        low=0,
        low_open=True,
        high=10000,
        warn_low=0.05,
        warn_hint="given in km? radii are metres",
    ),
    KeySpec(
        "obstacles",
        "polygon",
        Kind.POLYGON,
        "a building, pond or any outline; kept out grown by the same distances as a radius",
        "m",
        default_doc="none (a round obstacle)",
    ),
    KeySpec(
        "obstacles",
        "line",
        Kind.LINE,
        "a ditch, hedge or power line: its centre line, kept out over width",
        "m",
        default_doc="none",
    ),
    KeySpec(
        "obstacles",
        "width",
        Kind.NUMBER,
        "the line's full width",
        "m",
        default_doc="required with line",
        low=0,
        low_open=True,
        high=10000,
    ),
    # [mission]
    KeySpec(
        "mission",
        "origin",
        Kind.TABLE,
        "WGS84 of local (0, 0): { lat, lon, alt }; needed for mission files",
        default_doc="a lat/lon field's first vertex; none for a polygon field",
    ),
    KeySpec("mission.origin", "lat", Kind.NUMBER, "latitude", "deg", default=REQUIRED, low=-90, high=90),
    KeySpec("mission.origin", "lon", Kind.NUMBER, "longitude", "deg", default=REQUIRED, low=-180, high=180),
    KeySpec("mission.origin", "alt", Kind.NUMBER, "altitude AMSL", "m", default=0.0, low=-500, high=9000),
    KeySpec(
        "mission",
        "home",
        Kind.PLACE,
        "take-off and landing point, inside the flight area",
        "m",
        default_doc="the first pass's start",
        attr="home",
    ),
    KeySpec(
        "mission",
        "refill",
        Kind.PLACE,
        "refill / battery-swap point: every sortie takes off and lands here",
        "m",
        default_doc="home",
        attr="refill",
    ),
    *(
        KeySpec(f"mission.{place}", name, Kind.NUMBER, f"{place} {what}", "deg", default=REQUIRED, low=-lim, high=lim)
        for place in ("home", "refill")
        for name, what, lim in (("lat", "latitude", 90), ("lon", "longitude", 180))
    ),
    _choice("mission", "autopilot", Autopilot, Autopilot.ARDUPILOT, "the autopilot profile"),
    KeySpec(
        "mission",
        "chord_tolerance_m",
        Kind.NUMBER,
        "densified legs stay within this of the arcs",
        "m",
        default=0.1,
        low=0,
        low_open=True,
        high=10,
        attr="chord_tolerance_m",
    ),
    KeySpec(
        "mission",
        "min_waypoint_spacing_m",
        Kind.NUMBER,
        "no two waypoints closer",
        "m",
        default=0.3,
        low=0,
        high=100,
        attr="min_waypoint_spacing_m",
    ),
    _choice(
        "mission",
        "arc_mode",
        ArcMode,
        ArcMode.WAYPOINTS,
        "waypoints, or arc: one NAV_ARC_WAYPOINT per arc (ArduCopter 4.7+)",
    ),
    _choice("mission", "end", MissionEnd, MissionEnd.RTL, "the last item: RTL or LAND"),
    _choice(
        "mission",
        "altitude_frame",
        AltitudeFrame,
        AltitudeFrame.RELATIVE,
        "altitude above home, or above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT: ArduPilot with terrain data; "
        "not PX4)",
    ),
    KeySpec(
        "mission",
        "fence_tolerance_m",
        Kind.NUMBER,
        "the inclusion fence may reach this far beyond the flight area (fewer corners; doubled, then "
        "quadrupled, when the zones would not fit otherwise)",
        "m",
        default=FENCE_TOLERANCE_M,
        low=0.05,
        high=100,
        attr="fence_tolerance_m",
    ),
    *(
        KeySpec(
            "mission", name, Kind.WHOLE, f"override the profile's {name}", "items", default_doc=_CAP, low=1, high=100000
        )
        for name in ("mission_capacity", "fence_capacity", "max_fence_circles", "max_fence_vertices", "rally_capacity")
    ),
    # [spray]
    KeySpec(
        "spray",
        "rate_l_ha",
        Kind.NUMBER,
        "application rate; flow = rate x swath x ground speed / 10000 (L/s) while spraying",
        "L/ha",
        default_doc="none: no litres",
        low=0,
        low_open=True,
        high=2000,
        warn_high=500,
        warn_hint="given in L/m^2 or mL? rate_l_ha is litres per hectare",
        attr="rate_l_ha",
    ),
    KeySpec(
        "spray",
        "pump_max_l_min",
        Kind.NUMBER,
        "the pump's flow at 100 % output (ArduPilot SPRAY_PUMP_RATE is worked out from it)",
        "L/min",
        default_doc="none: no sprayer parameters",
        low=0,
        low_open=True,
        high=500,
        warn_high=100,
        warn_hint="given in L/h? pump_max_l_min is litres per minute",
        attr="pump_max_l_min",
    ),
    KeySpec(
        "spray",
        "pump_min_pct",
        Kind.WHOLE,
        "the pump's lowest output while spraying (SPRAY_PUMP_MIN)",
        "%",
        default=0,
        low=0,
        high=100,
        attr="pump_min_pct",
    ),
    KeySpec(
        "spray",
        "spinner_pwm",
        Kind.WHOLE,
        "spinner PWM while spraying (SPRAY_SPINNER)",
        "us",
        default_doc="left as the vehicle has it",
        low=1000,
        high=2000,
        attr="spinner_pwm",
    ),
    # [planner]
    _choice("planner", "method", Method, Method.IMPROVED, "the detour construction"),
    _choice("planner", "search", SearchName, SearchName.EXACT, "the side-choice search"),
    _choice(
        "planner",
        "normalization",
        Normalization,
        Normalization.ARCTAN,
        "arctan (the paper's Eq. 3) or relative (scale-free)",
    ),
    _choice("planner", "turning", Turning, Turning.AUTO, "the turning strategy"),
    _choice("planner", "spray_control", SprayMode, SprayMode.SECTION, "pump on per pass, or per section"),
    KeySpec("planner", "weights", Kind.TABLE, "objective weights { length, overlap_skip }", default_doc="0.5 / 0.5"),
    KeySpec(
        "planner.weights",
        "length",
        Kind.NUMBER,
        "beta1, weight of the length term",
        default=0.5,
        low=0,
        high=1e6,
        attr="w_length",
    ),
    KeySpec(
        "planner.weights",
        "overlap_skip",
        Kind.NUMBER,
        "beta2, weight of the area term",
        default=0.5,
        low=0,
        high=1e6,
        attr="w_overlap_skip",
    ),
    KeySpec("planner", "ga", Kind.TABLE, "the genetic algorithm's settings", default_doc="the paper's"),
    KeySpec("planner.ga", "population", Kind.WHOLE, "individuals", default=_G.population, low=2, high=5000),
    KeySpec("planner.ga", "generations", Kind.WHOLE, "generations", default=_G.generations, low=0, high=10000),
    KeySpec("planner.ga", "crossover", Kind.NUMBER, "crossover probability", default=_G.crossover, low=0, high=1),
    KeySpec("planner.ga", "mutation", Kind.NUMBER, "per-gene mutation probability", default=_G.mutation, low=0, high=1),
    KeySpec("planner.ga", "seed", Kind.WHOLE, "random seed", default=_G.seed, low=0, high=2**32 - 1),
    KeySpec(
        "planner.ga",
        "elite",
        Kind.WHOLE,
        "individuals kept unchanged (< population)",
        default=_G.elite,
        low=0,
        high=5000,
    ),
)

_BY_KEY = {(k.section, k.name): k for k in KEYS}


def key(section: str, name: str) -> KeySpec:
    """The row of ``[section] name``."""
    return _BY_KEY[(section, name)]


def keys_of(section: str) -> tuple[KeySpec, ...]:
    """Every key of one section, in declaration order."""
    return tuple(k for k in KEYS if k.section == section)


def sections() -> tuple[str, ...]:
    """Every section, in declaration order (``""`` is the top level)."""
    return tuple(dict.fromkeys(k.section for k in KEYS))


def default(section: str, name: str) -> Any:
    """The declared default of a key (for the spec dataclasses)."""
    return key(section, name).default


def _default_cell(k: KeySpec) -> str:
    if k.default is REQUIRED:
        return "**required**"
    if k.default is None:
        return k.default_doc or "none"
    value = k.default
    return f"`{value}`" if isinstance(value, str) else f"{value:g}" if isinstance(value, float) else str(value)


def reference_table() -> str:
    """The README's key reference (Markdown), generated from KEYS."""
    rows = ["| key | type and bounds | default | meaning |", "|---|---|---|---|"]
    for k in KEYS:
        plausible = []
        if k.warn_low is not None:
            plausible.append(f"warns under {k.warn_low:g}")
        if k.warn_high is not None:
            plausible.append(f"warns over {k.warn_high:g}")
        form = k.expected + (f"; {', '.join(plausible)}" if plausible else "")
        rows.append(f"| `{k.where}` | {form} | {_default_cell(k)} | {k.doc} |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.stdout.write(reference_table() + "\n")
