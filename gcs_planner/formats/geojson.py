"""The plan as GeoJSON (RFC 7946, lon/lat): field, flight area, zones, route, spray-on parts, waypoints."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from shapely.geometry import Point, Polygon

from ..core.route import Route
from ..geo import LocalFrame
from ..mission.bundle import MissionBundle
from ..mission.items import MissionType

__all__ = ["dump_geojson"]


def _lonlat(frame: LocalFrame, xy: Any) -> list[list[float]]:
    ll = frame.to_geo(np.asarray(xy, dtype=float))
    return [[round(float(lon), 8), round(float(lat), 8)] for lat, lon in ll]


def _polygon(frame: LocalFrame, poly: Polygon) -> list[list[list[float]]]:
    return [_lonlat(frame, poly.exterior.coords)] + [_lonlat(frame, r.coords) for r in poly.interiors]


def _feature(kind: str, geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": {"kind": kind, **props}}


def dump_geojson(route: Route, frame: LocalFrame, bundle: MissionBundle, field: Polygon, flight_area: Polygon) -> str:
    """A FeatureCollection a GIS or a browser map shows directly."""
    feats = [
        _feature("field", {"type": "Polygon", "coordinates": _polygon(frame, field)}),
        _feature("flight_area", {"type": "Polygon", "coordinates": _polygon(frame, flight_area)}),
    ]
    for z in route.plan.zones:
        circle = Point(z.center).buffer(z.radius_m, quad_segs=16)
        feats.append(
            _feature(
                "zone", {"type": "Polygon", "coordinates": _polygon(frame, circle)}, name=z.name, radius_m=z.radius_m
            )
        )
    xy, speed = route.sampled(0.05)
    feats.append(
        _feature(
            "route",
            {"type": "LineString", "coordinates": _lonlat(frame, xy)},
            length_m=route.total_length_m,
            turning=route.strategy,
        )
    )
    sprayed = []
    current: list[np.ndarray] = []
    for r in route.segments:
        if r.spraying:
            current.append(r.segment.sample(0.05))
            current.append(np.array([r.segment.end]))
        elif current:
            sprayed.append(_lonlat(frame, np.concatenate(current)))
            current = []
    if current:
        sprayed.append(_lonlat(frame, np.concatenate(current)))
    feats.append(_feature("spray_on", {"type": "MultiLineString", "coordinates": sprayed}))
    for it in bundle.mission:
        if it.has_position and it.mission_type == MissionType.MISSION:
            feats.append(
                _feature(
                    "waypoint",
                    {"type": "Point", "coordinates": [it.y / 1e7, it.x / 1e7]},
                    seq=it.seq,
                    command=it.command,
                    alt_m=it.z,
                )
            )
    return json.dumps({"type": "FeatureCollection", "features": feats}) + "\n"
