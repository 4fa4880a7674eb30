"""The validated, frozen mission: what a mission file says, and the objects each stage needs from it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import shapely
from shapely.geometry import Point, Polygon

from ..core.headland import HeadlandOrder
from ..core.modes import Normalization as NormalizationName
from ..core.modes import SearchName
from ..core.objective import ArctanNormalization, Normalization, Objective, RelativeNormalization
from ..core.obstacles import Zone, grown_outline
from ..core.pace import PaceLimits
from ..core.pass_angle import DEFAULT_ANGLE_DEG
from ..core.planner import Problem, with_auto_angle
from ..core.search import ExactSearch, GeneticSearch, Search
from ..core.spray import SprayControl
from ..core.vehicle import VehicleLimits
from ..errors import InputError, PlanningError
from ..geo import LocalFrame
from ..mission.convert import MissionSettings, SprayOutput
from ..mission.profiles import PROFILES, AutopilotProfile
from .reader import SpecWarning
from .schema import default

if TYPE_CHECKING:  # the sortie splitter loads only for a job in sorties or with a rate
    from ..core.sorties import Application, SortieLimits

__all__ = [
    "FieldSpec",
    "VehicleSpec",
    "ObstacleSpec",
    "PlannerSpec",
    "MissionSection",
    "SpraySection",
    "MissionSpec",
    "NORMALIZATIONS",
    "SEARCHES",
    "SpecWarning",
    "enclosing_circle",
]

SEARCHES = tuple(SearchName)
NORMALIZATIONS: dict[str, Normalization] = {
    NormalizationName.ARCTAN: ArctanNormalization(),
    NormalizationName.RELATIVE: RelativeNormalization(),
}


@dataclass(frozen=True, slots=True)
class FieldSpec:
    polygon: tuple[tuple[float, float], ...]  # local metres
    pass_angle_deg: float | str = default("field", "pass_angle_deg")  # degrees, or "auto"
    margin_m: float | None = default("field", "margin")  # None: 2 x the turn radius
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()  # no-fly / no-spray areas, local metres
    parts: int = 1  # polygons in a MultiPolygon field (only single-part fields are planned)
    headland_passes: int = default("field", "headland_passes")
    headland_order: str = default("field", "headland_order")


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    spray_radius_m: float
    speed_m_s: float
    min_turn_radius_m: float
    safety_distance_m: float = default("vehicle", "safety_distance")
    altitude_m: float = default("vehicle", "altitude")
    max_lateral_accel_m_s2: float | None = default("vehicle", "max_lateral_accel")  # None: speed^2 / r_z
    max_accel_m_s2: float = default("vehicle", "max_accel")
    min_speed_m_s: float = default("vehicle", "min_speed")
    tracking_margin_m: float = default("vehicle", "tracking_margin_m")
    corner_allowance_m: float = default("vehicle", "corner_allowance_m")
    max_altitude_m: float = default("vehicle", "max_altitude")
    spray: SprayOutput = SprayOutput()
    pump_latency_s: float = default("vehicle", "pump_latency_s")
    min_spray_segment_m: float = default("vehicle", "min_spray_segment_m")
    tank_l: float | None = default("vehicle", "tank_l")  # None: no tank limit
    flight_time_min: float | None = default("vehicle", "flight_time_min")  # None: no endurance limit
    reserve_l: float = default("vehicle", "reserve_l")
    reserve_min: float = default("vehicle", "reserve_min")
    swath_overlap_pct: float = default("vehicle", "swath_overlap_pct")

    def limits(self) -> VehicleLimits:
        """The limits every planning stage shares."""
        return VehicleLimits.from_cruise(
            self.speed_m_s,
            self.min_turn_radius_m,
            self.max_lateral_accel_m_s2,
            self.max_accel_m_s2,
            min(self.min_speed_m_s, self.speed_m_s),
        )


@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    name: str
    center: tuple[float, float]
    radius_m: float
    from_polygon: bool = False  # a polygon obstacle: ``polygon`` is its outline, center/radius its enclosing circle
    polygon: tuple[tuple[float, float], ...] | None = None  # local metres (a line with a width: its strip)

    @property
    def area_m2(self) -> float:
        """The obstacle's own area (without any safety distance)."""
        return Polygon(self.polygon).area if self.polygon is not None else math.pi * self.radius_m**2


@dataclass(frozen=True, slots=True)
class PlannerSpec:
    method: str = default("planner", "method")
    w_length: float = default("planner.weights", "length")
    w_overlap_skip: float = default("planner.weights", "overlap_skip")
    search: str = default("planner", "search")
    normalization: str = default("planner", "normalization")
    ga: GeneticSearch = GeneticSearch()
    turning: str = default("planner", "turning")
    spray_control: str = default("planner", "spray_control")

    def strategy(self, name: str | None = None) -> Search:
        """The side-choice search named ``name`` (default: the file's ``search``)."""
        return self.ga if (name or self.search) == "ga" else ExactSearch()


@dataclass(frozen=True, slots=True)
class MissionSection:
    home: tuple[float, float] | None = default("mission", "home")  # None: the first pass's start
    origin: tuple[float, float, float] | None = None  # lat, lon, alt AMSL
    autopilot: str = default("mission", "autopilot")
    chord_tolerance_m: float = default("mission", "chord_tolerance_m")
    min_waypoint_spacing_m: float = default("mission", "min_waypoint_spacing_m")
    arc_mode: str = default("mission", "arc_mode")
    end: str = default("mission", "end")
    limits: dict[str, int] = field(default_factory=dict)  # overrides of the profile's capacities
    refill: tuple[float, float] | None = default("mission", "refill")  # None: home
    altitude_frame: str = default("mission", "altitude_frame")
    fence_tolerance_m: float = default("mission", "fence_tolerance_m")


@dataclass(frozen=True, slots=True)
class SpraySection:
    rate_l_ha: float | None = default("spray", "rate_l_ha")  # None: no litres
    pump_max_l_min: float | None = default("spray", "pump_max_l_min")  # None: no sprayer parameters
    pump_min_pct: int = default("spray", "pump_min_pct")
    spinner_pwm: int | None = default("spray", "spinner_pwm")


@dataclass(frozen=True, slots=True)
class MissionSpec:
    """A whole mission file, validated. ``source`` names the file in error messages."""

    source: str
    field: FieldSpec
    vehicle: VehicleSpec
    obstacles: tuple[ObstacleSpec, ...]
    planner: PlannerSpec
    mission: MissionSection = MissionSection()
    spray: SpraySection = SpraySection()
    warnings: tuple[SpecWarning, ...] = ()  # implausible settings the plan went ahead with

    @property
    def margin_m(self) -> float:
        m = self.field.margin_m
        return 2.0 * self.vehicle.limits().turn_radius_m if m is None else m

    def zones(self) -> tuple[Zone, ...]:
        """Zones to keep clear of: r = r_d + r_1 (safety distance) + tracking margin + corner allowance.

        A polygon obstacle's zone is its outline grown by the same distances (``Zone.outline``),
        with its enclosing circle as centre and radius. Holes in the field are polygon zones too
        (grown by the tracking margin and corner allowance only), named ``hole1``, ...
        """
        v = self.vehicle
        grow_hole = v.tracking_margin_m + v.corner_allowance_m
        grow = v.safety_distance_m + grow_hole
        zones = []
        for o in self.obstacles:
            if o.polygon is None:
                zones.append(Zone(o.name, o.center, o.radius_m + grow))
            else:
                zones.append(_polygon_zone(o.name, o.polygon, grow, hole=False))
        for k, ring in enumerate(self.field.holes):
            zones.append(_polygon_zone(f"hole{k + 1}", ring, grow_hole, hole=True))
        return tuple(zones)

    def obstacle_shapes(self) -> list[tuple[Polygon, float]]:
        """The obstacles and holes themselves (local metres), each with the distance its zone adds."""
        v = self.vehicle
        grow_hole = v.tracking_margin_m + v.corner_allowance_m
        grow = v.safety_distance_m + grow_hole
        out = [
            (Polygon(o.polygon) if o.polygon is not None else Point(o.center).buffer(o.radius_m, 32), grow)
            for o in self.obstacles
        ]
        return out + [(h, grow_hole) for h in self.hole_polygons()]

    def problem(self) -> Problem:
        """The pure planning problem this file describes (``pass_angle_deg = "auto"`` resolved)."""
        problem = Problem(
            field=Polygon(self.field.polygon),
            pass_angle_rad=math.radians(
                DEFAULT_ANGLE_DEG if self.field.pass_angle_deg == "auto" else float(self.field.pass_angle_deg)
            ),
            spray_radius_m=self.vehicle.spray_radius_m,
            turn_radius_m=self.vehicle.limits().turn_radius_m,
            zones=self.zones(),
            margin_m=self.margin_m,
            objective=Objective(
                self.planner.w_length, self.planner.w_overlap_skip, NORMALIZATIONS[self.planner.normalization]
            ),
            swath_overlap_pct=self.vehicle.swath_overlap_pct,
            headland_passes=self.field.headland_passes,
            headland_first=self.field.headland_order == HeadlandOrder.FIRST,
        )
        if self.field.pass_angle_deg != "auto":
            return problem
        try:
            return with_auto_angle(problem, self.vehicle.limits())
        except PlanningError as exc:  # the headland leaves no single area for the passes
            raise InputError(self.source, exc.key or "[field] pass_angle_deg", str(exc)) from None

    def frame(self) -> LocalFrame | None:
        """The local frame at ``[mission] origin``; None when the file has none (no mission files)."""
        o = self.mission.origin
        return None if o is None else LocalFrame(*o)

    def profile(self) -> AutopilotProfile:
        return PROFILES[self.mission.autopilot].with_overrides(**self.mission.limits)

    def mission_settings(self) -> MissionSettings:
        m = self.mission
        return MissionSettings(
            altitude_m=self.vehicle.altitude_m,
            chord_tolerance_m=m.chord_tolerance_m,
            min_waypoint_spacing_m=m.min_waypoint_spacing_m,
            arc_mode=m.arc_mode,
            end=m.end,
            spray=self.vehicle.spray,
            altitude_frame=m.altitude_frame,
        )

    def spray_control(self, mode: str | None = None) -> SprayControl:
        return SprayControl(
            mode or self.planner.spray_control,
            self.vehicle.pump_latency_s,
            self.vehicle.min_spray_segment_m,
            pace=self.pace_limits(),
        )

    @property
    def split_into_sorties(self) -> bool:
        """True when a tank or an endurance limit splits the job into sorties."""
        v = self.vehicle
        return v.tank_l is not None or v.flight_time_min is not None

    def sortie_limits(self, mission_capacity: int | None) -> SortieLimits:
        """What one sortie may use: litres, seconds and mission items (None: unlimited)."""
        from ..core.sorties import SortieLimits

        v = self.vehicle
        return SortieLimits(
            litres=None if v.tank_l is None else v.tank_l - v.reserve_l,
            flight_time_s=None if v.flight_time_min is None else 60.0 * (v.flight_time_min - v.reserve_min),
            items=mission_capacity,
            pump_lead_m=v.speed_m_s * v.pump_latency_s,
            chord_tol_m=self.mission.chord_tolerance_m,
            pump_latency_s=v.pump_latency_s,
            pace=self.pace_limits(),
        )

    def pace_limits(self) -> PaceLimits:
        """How the vehicle flies its mission (ArduCopter's waypoint navigation, ``core.pace``)."""
        m = self.mission
        return PaceLimits(
            self.vehicle.limits().max_lateral_accel_m_s2,
            altitude_m=self.vehicle.altitude_m,
            chord_tol_m=m.chord_tolerance_m,
            min_spacing_m=m.min_waypoint_spacing_m,
        )

    def application(self) -> Application | None:
        """The application rate over this swath; None without ``[spray] rate_l_ha``."""
        rate = self.spray.rate_l_ha
        if rate is None:
            return None
        from ..core.sorties import Application

        return Application(rate, 2.0 * self.vehicle.spray_radius_m)

    def hole_polygons(self) -> list[Polygon]:
        return [Polygon(h) for h in self.field.holes]


def _polygon_zone(name: str, ring: tuple[tuple[float, float], ...], grow_m: float, *, hole: bool) -> Zone:
    outline = grown_outline(Polygon(ring), grow_m)
    c, r = enclosing_circle(outline)
    return Zone(name, c, r * (1.0 + 1e-9) + 1e-9, outline, hole)  # the circle holds every vertex


def enclosing_circle(ring: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], float]:
    """Centre and radius of the smallest circle containing the polygon ``ring`` (local metres)."""
    poly = Polygon(ring)
    circle = shapely.minimum_bounding_circle(poly)
    c = circle.centroid
    return (float(c.x), float(c.y)), float(shapely.minimum_bounding_radius(poly))
