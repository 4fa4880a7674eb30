"""Fields and obstacles in geographic coordinates: GeoJSON and KML input.

Conventions (documented in the README):
- the field is the Polygon or MultiPolygon feature (Placemark) whose ``role`` is ``field``, or
  else the first one whose ``role`` is not ``obstacle``; its holes are no-fly / no-spray areas;
- obstacles are Point features with a ``radius`` property (metres), Polygon features with
  ``role = "obstacle"`` (kept out by their outline), and LineString features with a ``width``
  property (metres: a ditch, hedge or power line; KML: ExtendedData ``width``);
- an obstacle's name is its ``name`` property (KML: the Placemark name).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from .rings import RING_FORM, RingError, open_ring

__all__ = ["GeoRing", "GeoPolygon", "GeoObstacle", "GeoField", "load_geojson_field", "load_kml_field"]

GeoRing = tuple[tuple[float, float], ...]  # (lat, lon) pairs, open: the first vertex is not repeated
MAX_RADIUS_M = 10000.0  # an obstacle's radius, as for [[obstacles]] radius


@dataclass(frozen=True, slots=True)
class GeoPolygon:
    exterior: GeoRing
    holes: tuple[GeoRing, ...]


@dataclass(frozen=True, slots=True)
class GeoObstacle:
    name: str
    point: tuple[float, float] | None  # (lat, lon) for a point obstacle
    radius_m: float | None
    outline: GeoRing | None  # for a polygon obstacle
    line: tuple[tuple[float, float], ...] | None = None  # (lat, lon) points of a line obstacle (ditch, hedge)
    width_m: float | None = None  # the line's full width


@dataclass(frozen=True, slots=True)
class GeoField:
    parts: tuple[GeoPolygon, ...]
    obstacles: tuple[GeoObstacle, ...]


def _position(c: Any, source: str, key: str) -> tuple[float, float]:
    """One [lon, lat(, alt)] position -> (lat, lon), range-checked."""
    ok = isinstance(c, list) and len(c) >= 2
    if not ok or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in c[:2]):
        raise InputError(source, key, f"expected [lon, lat] positions of finite numbers, got {c!r}")
    lon, lat = float(c[0]), float(c[1])
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        swapped = " (looks like [lat, lon]: positions are [lon, lat])" if abs(lon) <= 90 < abs(lat) <= 180 else ""
        raise InputError(
            source, key, f"position out of range: lon {lon}, lat {lat} (expected |lon| <= 180, |lat| <= 90){swapped}"
        )
    return lat, lon


def _ring(coords: Any, source: str, key: str) -> GeoRing:
    """A ring of [lon, lat] positions, closed or not -> open (lat, lon) ring, checked."""
    if not isinstance(coords, list):
        raise InputError(source, key, f"expected a ring: a list of [lon, lat] positions, got {coords!r}")
    latlon = [_position(c, source, key) for c in coords]
    try:
        lonlat = open_ring([(lon, lat) for lat, lon in latlon])
    except RingError as exc:
        raise InputError(source, key, f"{exc}; expected a ring of {RING_FORM}") from None
    return tuple((lat, lon) for lon, lat in lonlat)


def _polygons(geom: dict[str, Any], source: str, key: str) -> list[GeoPolygon]:
    kind, coords = geom.get("type"), geom.get("coordinates")
    polys = [coords] if kind == "Polygon" else coords if kind == "MultiPolygon" else None
    if not isinstance(polys, list) or not polys:
        raise InputError(source, key, f"expected a Polygon or MultiPolygon with coordinates, got {kind!r}")
    out = []
    for k, rings in enumerate(polys):
        if not isinstance(rings, list) or not rings:
            raise InputError(source, f"{key}[{k}]", "expected a list of rings")
        where = key if kind == "Polygon" else f"{key}.coordinates[{k}]"
        out.append(
            GeoPolygon(
                _ring(rings[0], source, f"{where} exterior ring"),
                tuple(_ring(r, source, f"{where} hole {h}") for h, r in enumerate(rings[1:], start=1)),
            )
        )
    return out


def load_geojson_field(text: str, source: str) -> GeoField:
    """Field and obstacles from a GeoJSON FeatureCollection (or a single Feature)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            source, "file", f"not JSON ({exc.msg} at line {exc.lineno}); expected a GeoJSON FeatureCollection"
        ) from None
    feats = doc.get("features") if isinstance(doc, dict) and doc.get("type") == "FeatureCollection" else [doc]
    if not isinstance(feats, list):
        raise InputError(source, "features", "expected a list of features")
    field: list[GeoPolygon] | None = None
    obstacles: list[GeoObstacle] = []
    for i, f in enumerate(feats):
        key = f"features[{i}]"
        if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
            raise InputError(source, key, "expected a Feature with a geometry")
        props = f.get("properties") or {}
        if not isinstance(props, dict):
            raise InputError(source, f"{key}.properties", f"expected an object, got {props!r}")
        role, geom = props.get("role"), f["geometry"]
        name = str(props.get("name", f"O{len(obstacles) + 1}"))
        if geom.get("type") == "Point":
            obstacles.append(
                _point_obstacle(
                    name,
                    geom.get("coordinates"),
                    props.get("radius"),
                    source,
                    f"{key}.geometry",
                    f"{key}.properties.radius",
                )
            )
        elif geom.get("type") == "LineString":
            obstacles.append(_line_obstacle(name, geom.get("coordinates"), props.get("width"), source, key))
        elif role == "obstacle":
            (poly,) = _polygons(geom, source, f"{key}.geometry")[:1]
            obstacles.append(GeoObstacle(name, None, None, poly.exterior))
        elif field is None or role == "field":
            field = _polygons(geom, source, f"{key}.geometry")
    if not field:
        raise InputError(source, "features", "no field polygon (a Polygon or MultiPolygon feature)")
    return GeoField(tuple(field), tuple(obstacles))


def _point_obstacle(name: str, coords: Any, radius: Any, source: str, key: str, radius_key: str) -> GeoObstacle:
    point = _position(coords, source, key)
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not 0 < radius <= MAX_RADIUS_M:
        raise InputError(
            source,
            radius_key,
            f"expected a radius in metres > 0 and <= {MAX_RADIUS_M:g}, got {radius!r}",
        )
    return GeoObstacle(name, point, float(radius), None)


def _line_obstacle(name: str, coords: Any, width: Any, source: str, key: str) -> GeoObstacle:
    """A LineString with a ``width`` property (metres): a ditch, hedge or power-line corridor."""
    if not isinstance(coords, list) or len(coords) < 2:
        raise InputError(
            source, f"{key}.geometry", f"expected a LineString of >= 2 [lon, lat] positions, got {coords!r}"
        )
    points = tuple(_position(c, source, f"{key}.geometry") for c in coords)
    if isinstance(width, bool) or not isinstance(width, (int, float)) or not 0 < width <= MAX_RADIUS_M:
        raise InputError(
            source,
            f"{key}.properties.width",
            f"expected the line's width in metres > 0 and <= {MAX_RADIUS_M:g}, got {width!r}",
        )
    return GeoObstacle(name, None, None, None, points, float(width))


_KML = "{http://www.opengis.net/kml/2.2}"


def _kml_tuples(text: str, source: str, key: str) -> list[list[float]]:
    """A KML coordinates text ("lon,lat[,alt]" tuples separated by white space) -> [lon, lat] lists."""
    out = []
    for tup in text.split():
        parts = tup.split(",")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            values = [float(v) for v in parts]
        except ValueError:
            raise InputError(source, key, f"expected lon,lat[,alt] tuples of numbers, got {tup!r}") from None
        out.append(values[:2])
    return out


def _kml_ring(el: ET.Element | None, source: str, key: str) -> GeoRing:
    text = el.findtext(f"{_KML}LinearRing/{_KML}coordinates") if el is not None else None
    if not text or not text.strip():
        raise InputError(source, key, "expected a LinearRing with coordinates (lon,lat[,alt] tuples)")
    return _ring(_kml_tuples(text, source, key), source, key)


def _kml_point(pm: ET.Element, source: str, key: str) -> list[float] | None:
    """The [lon, lat] of a Placemark's Point; None when it has no Point."""
    point = pm.find(f".//{_KML}Point")
    if point is None:
        return None
    text = point.findtext(f"{_KML}coordinates") or ""
    coords = _kml_tuples(text, source, f"{key}.Point.coordinates")
    if len(coords) != 1:
        raise InputError(
            source, f"{key}.Point.coordinates", f"expected one lon,lat[,alt] tuple, got {len(coords)}: {text.strip()!r}"
        )
    return coords[0]


def load_kml_field(text: str, source: str) -> GeoField:
    """Field and obstacles from KML Placemarks (Polygon with outer/inner boundaries, Point)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(source, "file", f"not XML ({exc}); expected a KML document") from None
    field: list[GeoPolygon] | None = None
    obstacles: list[GeoObstacle] = []
    for i, pm in enumerate(root.iter(f"{_KML}Placemark")):
        key = f"Placemark[{i}]"
        name = (pm.findtext(f"{_KML}name") or f"O{len(obstacles) + 1}").strip()
        data = {d.get("name"): (d.findtext(f"{_KML}value") or "").strip() for d in pm.iter(f"{_KML}Data")}
        role = data.get("role")
        lonlat = _kml_point(pm, source, key)
        if lonlat is not None:
            try:
                radius: Any = float(data.get("radius", ""))
            except ValueError:
                radius = data.get("radius")
            obstacles.append(
                _point_obstacle(name, lonlat, radius, source, f"{key}.Point.coordinates", f"{key}.ExtendedData radius")
            )
            continue
        line = pm.find(f".//{_KML}LineString/{_KML}coordinates")
        if line is not None and line.text:
            try:
                pts: Any = [[float(v) for v in tup.split(",")[:2]] for tup in line.text.split()]
            except ValueError:
                pts = line.text.strip()
            try:
                width: Any = float(data.get("width", ""))
            except ValueError:
                width = data.get("width")
            obstacles.append(_line_obstacle(name, pts, width, source, key))
            continue
        polys = [
            GeoPolygon(
                _kml_ring(p.find(f"{_KML}outerBoundaryIs"), source, f"{key}.outerBoundaryIs"),
                tuple(
                    _kml_ring(h, source, f"{key}.innerBoundaryIs[{k}]")
                    for k, h in enumerate(p.findall(f"{_KML}innerBoundaryIs"))
                ),
            )
            for p in pm.iter(f"{_KML}Polygon")
        ]
        if not polys:
            continue
        if role == "obstacle":
            obstacles.append(GeoObstacle(name, None, None, polys[0].exterior))
        elif field is None or role == "field":
            field = polys
    if not field:
        raise InputError(source, "Placemark", "no field Polygon")
    return GeoField(tuple(field), tuple(obstacles))
