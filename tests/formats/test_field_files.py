"""Fields in lat/lon: GeoJSON and KML, holes as no-fly zones, polygon obstacles as enclosing circles."""

import json

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.geo import LocalFrame
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.checkers import assert_path_clears_zones

ORIGIN = (47.3977, 8.5456, 488.0)
FRAME = LocalFrame(*ORIGIN)


def _ring(xy):
    ll = FRAME.to_geo(np.array(xy + [xy[0]]))
    return [[float(lon), float(lat)] for lat, lon in ll]


FIELD = [[0, 0], [60, 0], [60, 40], [0, 40]]
HOLE = [[28, 18], [34, 18], [34, 22], [28, 22]]
SHED = [[10, 30], [13, 30], [13, 33], [10, 33]]


def _mission(tmp_path, field_key, field_file):
    (tmp_path / "m.toml").write_text(f"""
[mission]
origin = {{ lat = {ORIGIN[0]}, lon = {ORIGIN[1]}, alt = {ORIGIN[2]} }}
[field]
{field_key} = "{field_file}"
[vehicle]
spray_radius = 2.0
speed = 4.0
min_turn_radius = 2.0
max_lateral_accel = 8.0
""")
    return tmp_path / "m.toml"


def test_geojson_field_with_hole_point_and_polygon_obstacles(tmp_path):
    pole = FRAME.to_geo(np.array([[45.0, 12.0]]))[0]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "field"},
                "geometry": {"type": "Polygon", "coordinates": [_ring(FIELD), _ring(HOLE)]},
            },
            {
                "type": "Feature",
                "properties": {"name": "pole", "radius": 0.5},
                "geometry": {"type": "Point", "coordinates": [float(pole[1]), float(pole[0])]},
            },
            {
                "type": "Feature",
                "properties": {"name": "shed", "role": "obstacle"},
                "geometry": {"type": "Polygon", "coordinates": [_ring(SHED)]},
            },
        ],
    }
    (tmp_path / "f.geojson").write_text(json.dumps(doc))
    spec = load_mission(_mission(tmp_path, "geojson", "f.geojson"))
    assert np.allclose(spec.field.polygon, FIELD, atol=1e-3)
    assert len(spec.field.holes) == 1
    by = {o.name: o for o in spec.obstacles}
    assert by["pole"].center == pytest.approx((45.0, 12.0), abs=1e-3) and by["pole"].radius_m == 0.5
    assert by["shed"].from_polygon and by["shed"].radius_m == pytest.approx(1.5 * 2**0.5, abs=1e-3)
    zones = {z.name: z for z in spec.zones()}
    assert zones["hole1"].radius_m >= (3**2 + 2**2) ** 0.5  # the hole's enclosing circle
    planned = plan_mission(spec)
    assert_path_clears_zones(planned.route.sampled(0.05)[0], spec.problem().zones)
    # every zone fenced once: the hole was an exclusion polygon and, as a zone, a circle too
    assert sorted(planned.fence.fenced) == sorted(z.name for z in spec.zones()) and not planned.fence.left_out


def test_kml_field(tmp_path):
    def coords(xy):
        return " ".join(f"{lon},{lat},0" for lon, lat in _ring(xy))

    kml = f"""<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document>
<Placemark><name>field</name><Polygon>
<outerBoundaryIs><LinearRing><coordinates>{coords(FIELD)}</coordinates></LinearRing></outerBoundaryIs>
<innerBoundaryIs><LinearRing><coordinates>{coords(HOLE)}</coordinates></LinearRing></innerBoundaryIs>
</Polygon></Placemark>
<Placemark><name>tree</name><ExtendedData><Data name="radius"><value>1.5</value></Data></ExtendedData>
<Point><coordinates>{_ring([[20, 10]])[0][0]},{_ring([[20, 10]])[0][1]},0</coordinates></Point></Placemark>
</Document></kml>"""
    (tmp_path / "f.kml").write_text(kml)
    spec = load_mission(_mission(tmp_path, "kml", "f.kml"))
    assert np.allclose(spec.field.polygon, FIELD, atol=1e-3) and len(spec.field.holes) == 1
    (tree,) = spec.obstacles
    assert tree.center == pytest.approx((20.0, 10.0), abs=1e-3) and tree.radius_m == 1.5


def test_point_without_radius_is_a_clear_error(tmp_path):
    doc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [_ring(FIELD)]}},
            {"type": "Feature", "properties": {"name": "p"}, "geometry": {"type": "Point", "coordinates": [8.5, 47.3]}},
        ],
    }
    (tmp_path / "f.geojson").write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"features\[1\]\.properties\.radius"):
        load_mission(_mission(tmp_path, "geojson", "f.geojson"))
