"""Whole-mission sanity: impossible combinations are errors, implausible ones warnings.

Single keys are bounded by their schema rows; what needs several keys is checked here, before
any planning, so errors name the real cause (a home outside the flight area, a field 5,000 km
from its origin) instead of a planner symptom.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from ..core.passes import pass_axes
from .model import MissionSpec
from .reader import Reader

__all__ = [
    "check_plausible",
    "check_origin_near",
    "MAX_FIELD_AREA_M2",
    "MAX_PASSES",
    "MAX_ORIGIN_DISTANCE_M",
    "MAX_TURN_RADIUS_M",
    "PLAUSIBLE_AREA_M2",
    "PLAUSIBLE_LATERAL_G",
]

MAX_FIELD_AREA_M2 = 100e6  # 100 km^2 (10,000 ha): ten times the largest field one flight plan covers
MAX_PASSES = 2000
MAX_ORIGIN_DISTANCE_M = 50e3  # local metres are exact near the origin only (scale error 1e-5 at 50 km)
MAX_TURN_RADIUS_M = 1000.0
PLAUSIBLE_AREA_M2 = (100.0, 10e6)  # under 100 m^2 or over 10 km^2: probably a unit mistake
PLAUSIBLE_LATERAL_G = 0.5
G_M_S2 = 9.80665


@cache
def _geod() -> Any:
    """WGS84 geodesics; pyproj loads on first use (only files with lat/lon fields need it)."""
    from pyproj import Geod

    return Geod(ellps="WGS84")


def _km(m: float) -> str:
    return f"{m / 1000:,.0f} km" if m >= 10e3 else f"{m / 1000:.1f} km"


def check_origin_near(rd: Reader, where: str, latlon: np.ndarray, origin: tuple[float, float], given: bool) -> None:
    """A lat/lon field must lie within MAX_ORIGIN_DISTANCE_M of ``[mission] origin``.

    ``latlon`` is (N, 2) lat/lon of the field; when swapping lat and lon of the origin or of the
    field would bring them together, the message says so.
    """
    lat, lon = latlon[:, 0], latlon[:, 1]

    def far(olat: float, olon: float, la: np.ndarray, lo: np.ndarray) -> float:
        _, _, d = _geod().inv(np.full(len(la), olon), np.full(len(la), olat), lo, la)
        return float(np.max(d))

    d = far(origin[0], origin[1], lat, lon)
    if d <= MAX_ORIGIN_DISTANCE_M:
        return
    # swapping the origin or swapping the field is the same test: lat <-> lon on one side
    swapped = given and bool(np.all(np.abs(lon) <= 90)) and far(origin[0], origin[1], lon, lat) <= MAX_ORIGIN_DISTANCE_M
    hint = ": the origin or the field has lat and lon swapped (GeoJSON and KML give lon first)" if swapped else ""
    raise rd.fail(
        where,
        f"the field reaches {_km(d)} from [mission] origin (at most {_km(MAX_ORIGIN_DISTANCE_M)}){hint}",
    )


def check_plausible(spec: MissionSpec, rd: Reader, field_key: str) -> None:
    """Raise InputError for what cannot be planned; add warnings to ``rd`` for what is doubtful."""
    field = Polygon(spec.field.polygon)
    area = field.area
    if area > MAX_FIELD_AREA_M2:
        raise rd.fail(
            field_key,
            f"the field is {area / 1e6:.3g} km^2, over the {MAX_FIELD_AREA_M2 / 1e6:g} km^2 limit "
            "(coordinates are metres: split the field, or check the unit)",
        )
    if spec.frame() is not None and field_key == "[field] polygon":
        reach = float(np.max(np.hypot(*np.asarray(spec.field.polygon).T)))
        if reach > MAX_ORIGIN_DISTANCE_M:
            raise rd.fail(
                field_key,
                f"the field reaches {_km(reach)} from [mission] origin (at most {_km(MAX_ORIGIN_DISTANCE_M)}; "
                "local coordinates are metres from the origin)",
            )
    v = spec.vehicle
    limits = v.limits()
    if limits.turn_radius_m > MAX_TURN_RADIUS_M:
        raise rd.fail(
            "[vehicle] max_lateral_accel",
            f"speed^2 / max_lateral_accel gives a {limits.turn_radius_m:.3g} m turn radius, over the "
            f"{MAX_TURN_RADIUS_M:g} m limit",
        )
    angle = spec.field.pass_angle_deg
    _, normal = pass_axes(math.radians(90.0 if angle == "auto" else float(angle)))  # "auto": bounded at 90 deg
    across = np.asarray(spec.field.polygon) @ np.asarray(normal)
    width = float(across.max() - across.min())
    swath = 2.0 * v.spray_radius_m
    passes = math.ceil(width / swath)
    if passes > MAX_PASSES:
        raise rd.fail(
            "[vehicle] spray_radius",
            f"a {swath:g} m swath over a field {width:,.0f} m across needs {passes:,} passes, over the "
            f"{MAX_PASSES:,} limit (spray_radius is half the swath, in metres)",
        )
    if spec.mission.home is not None:
        area_poly = spec.problem().flight_area
        home = Point(spec.mission.home)
        if not area_poly.buffer(1e-9).contains(home):
            raise rd.fail(
                "[mission] home",
                f"{list(spec.mission.home)} is outside the flight area (the field grown by its margin, "
                f"{spec.margin_m:g} m), {home.distance(area_poly):.2f} m from it: take off in the field or its margin",
            )
    # implausible but possible
    lo, hi = PLAUSIBLE_AREA_M2
    if area < lo:
        km = " (coordinates are metres: were they given in km?)" if area < 1.0 else ""
        rd.warn(field_key, f"the field is only {area:.3g} m^2, under {lo:g} m^2{km}")
    elif area > hi:
        rd.warn(field_key, f"the field is {area / 1e6:.3g} km^2, over {hi / 1e6:g} km^2: check the unit (metres)")
    if swath > width:
        rd.warn(
            "[vehicle] spray_radius",
            f"the swath (2 x {v.spray_radius_m:g} m) is wider than the field ({width:.3g} m across the passes): "
            "spray lands off the field",
        )
    a_turn = v.speed_m_s**2 / limits.turn_radius_m
    if v.max_lateral_accel_m_s2 is None and a_turn > PLAUSIBLE_LATERAL_G * G_M_S2:  # a stated value is deliberate
        rd.warn(
            "[vehicle] speed",
            f"a turn of radius {limits.turn_radius_m:.3g} m at {v.speed_m_s:g} m/s needs {a_turn:.3g} m/s^2 "
            f"({a_turn / G_M_S2:.2f} g) lateral acceleration, over {PLAUSIBLE_LATERAL_G:g} g "
            "(set [vehicle] max_lateral_accel if the aircraft turns that hard)",
        )
