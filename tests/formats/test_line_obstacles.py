"""Line obstacles with a width (ditches, hedges) from GeoJSON and KML, kept out by their strip."""

import json

import numpy as np
import pytest
from shapely.geometry import Polygon

from gcs_planner.errors import InputError
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.checkers import assert_path_clears_zones
from tests.formats.test_field_files import FIELD, _mission, _ring

DITCH = [[10, 20], [50, 20]]


def _line(xy):
    return _ring(xy)[:-1]  # the positions, not closed


def _geojson(tmp_path, width):
    props = {"name": "ditch"} if width is None else {"name": "ditch", "width": width}
    doc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [_ring(FIELD)]}},
            {"type": "Feature", "properties": props, "geometry": {"type": "LineString", "coordinates": _line(DITCH)}},
        ],
    }
    (tmp_path / "f.geojson").write_text(json.dumps(doc))
    return _mission(tmp_path, "geojson", "f.geojson")


def test_geojson_line_with_width_is_a_polygon_obstacle_and_plans_clear(tmp_path):
    spec = load_mission(_geojson(tmp_path, 3.0))
    (ditch,) = spec.obstacles
    assert ditch.polygon is not None and Polygon(ditch.polygon).area == pytest.approx(40 * 3.0, rel=1e-3)
    (zone,) = spec.zones()
    assert zone.outline is not None and zone.radius_m > 20.0
    planned = plan_mission(spec)
    assert_path_clears_zones(planned.route.sampled(0.02)[0], spec.problem().zones)


def test_geojson_line_without_width_is_one_line_exit_2(tmp_path):
    with pytest.raises(InputError, match=r"features\[1\]\.properties\.width") as exc:
        load_mission(_geojson(tmp_path, None))
    assert "\n" not in str(exc.value) and exc.value.exit_code == 2


def test_kml_line_with_width(tmp_path):
    def coords(xy):
        return " ".join(f"{lon},{lat},0" for lon, lat in xy)

    kml = f"""<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document>
<Placemark><name>field</name><Polygon>
<outerBoundaryIs><LinearRing><coordinates>{coords(_ring(FIELD))}</coordinates></LinearRing></outerBoundaryIs>
</Polygon></Placemark>
<Placemark><name>hedge</name><ExtendedData><Data name="width"><value>1.5</value></Data></ExtendedData>
<LineString><coordinates>{coords(_line(DITCH))}</coordinates></LineString></Placemark>
</Document></kml>"""
    (tmp_path / "f.kml").write_text(kml)
    spec = load_mission(_mission(tmp_path, "kml", "f.kml"))
    (hedge,) = spec.obstacles
    assert hedge.name == "hedge" and hedge.polygon is not None
    xs = np.array(hedge.polygon)
    assert xs[:, 0].min() == pytest.approx(10.0, abs=1e-3) and xs[:, 1].max() == pytest.approx(20.75, abs=1e-3)
