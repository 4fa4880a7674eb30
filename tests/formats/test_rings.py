"""Rings closed or not, in GeoJSON, KML and TOML; one fixture per defect: exit 2, one line, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
from shapely.geometry import Polygon

from gcs_planner.cli import main
from gcs_planner.formats.rings import RingError, open_ring
from gcs_planner.spec import load_mission

FIELDS = Path(__file__).resolve().parents[1] / "fixtures" / "fields"
FIELD = [[0, 0], [420, 0], [450, 150], [400, 300], [200, 330], [30, 290], [-20, 140]]  # as in make_broken_fields

# fixture -> what the one error line must name (the element or key at fault)
DEFECTS = {
    "self_intersecting_ring.geojson": ("features[0].geometry exterior ring", "Self-intersection"),
    "zero_area_ring.geojson": ("features[0].geometry exterior ring", "zero area"),
    "two_distinct_points.geojson": ("features[0].geometry exterior ring", "only 2 distinct vertices"),
    "lat_over_90.geojson": ("features[0].geometry exterior ring", "lat 91.0"),
    "lon_over_180.geojson": ("features[0].geometry exterior ring", "lon 181.0"),
    "nan_position.geojson": ("features[0].geometry exterior ring", "finite numbers"),
    "not_json.geojson": ("file", "not JSON"),
    "geometry_missing.geojson": ("features[0]", "with a geometry"),
    "coordinates_not_a_list.geojson": ("features[0].geometry exterior ring", "a list of [lon, lat] positions"),
    "hole_self_intersecting.geojson": ("features[0].geometry hole 1", "Self-intersection"),
    "point_one_number.kml": ("Placemark[1].Point.coordinates", "lon,lat[,alt]"),
    "point_two_tuples.kml": ("Placemark[1].Point.coordinates", "expected one lon,lat[,alt] tuple, got 2"),
    "point_not_numbers.kml": ("Placemark[1].Point.coordinates", "'east,north'"),
    "point_empty.kml": ("Placemark[1].Point.coordinates", "got 0"),
    "point_lat_over_90.kml": ("Placemark[1].Point.coordinates", "lat 95.0"),
    "coordinates_not_numbers.kml": ("Placemark[0].outerBoundaryIs", "'x,y'"),
    "ring_self_intersecting.kml": ("Placemark[0].outerBoundaryIs", "Self-intersection"),
    "ring_two_distinct_points.kml": ("Placemark[0].outerBoundaryIs", "only 2 distinct vertices"),
    "not_xml.kml": ("file", "not XML"),
    "polygon_self_intersecting.toml": ("[field] polygon", "Self-intersection"),
    "polygon_zero_area.toml": ("[field] polygon", "zero area"),
    "polygon_two_distinct_points.toml": ("[field] polygon", "only 2 distinct vertices"),
    "polygon_nan.toml": ("[field] polygon[1]", "[x, y] in metres"),
    "hole_outside_field.toml": ("[field] holes", "not inside the field"),
    "hole_self_intersecting.toml": ("[field] holes[0]", "Self-intersection"),
    "holes_overlapping.toml": ("[field] holes", "overlap"),
}


def _mission(tmp_path: Path, field_file: Path) -> Path:
    """A mission whose field is ``field_file`` (a .toml fixture is a mission itself)."""
    if field_file.suffix == ".toml":
        return field_file
    path = tmp_path / "m.toml"
    path.write_text(
        "[mission]\norigin = { lat = 47.3977, lon = 8.5456, alt = 488.0 }\nmission_capacity = 5000\n"
        f'[field]\n{field_file.suffix[1:]} = "{field_file.as_posix()}"\n'
        "[vehicle]\nspray_radius = 3.0\nspeed = 5.0\nmin_turn_radius = 3.0\nmax_lateral_accel = 9.0\n"
    )
    return path


def test_every_defect_fixture_is_tested():
    on_disk = {p.name for p in FIELDS.iterdir() if not p.name.startswith("good_")}
    assert on_disk == set(DEFECTS)


@pytest.mark.parametrize("name", sorted(DEFECTS))
def test_defect_is_one_line_exit_2_naming_file_and_element(name, tmp_path, capsys):
    element, words = DEFECTS[name]
    fixture = FIELDS / name
    out = tmp_path / "out"
    code = main(["plan", str(_mission(tmp_path, fixture)), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("gcs-plan: error: "), err
    assert f"{fixture}: {element}: " in err[0] and words in err[0], err[0]
    assert "expected" in err[0], "the line says the expected form"
    assert not out.exists(), "nothing written"


@pytest.mark.parametrize("kind", ["geojson", "kml"])
def test_unclosed_ring_keeps_every_vertex_and_the_area_of_the_closed_one(kind, tmp_path):
    closed = load_mission(_mission(tmp_path, FIELDS / f"good_closed.{kind}")).field.polygon
    unclosed = load_mission(_mission(tmp_path, FIELDS / f"good_unclosed.{kind}")).field.polygon
    assert len(closed) == len(unclosed) == len(FIELD) == 7
    a_closed, a_unclosed = Polygon(closed).area, Polygon(unclosed).area
    assert a_unclosed == pytest.approx(a_closed, rel=1e-12)
    assert a_closed == pytest.approx(Polygon(FIELD).area, rel=1e-6)  # all 13.4 ha, no corner lost
    assert Polygon(FIELD[:-1]).area < 0.97 * Polygon(FIELD).area, "dropping the last corner would lose 0.5 ha"


def test_toml_polygon_closed_or_not(tmp_path):
    def area(polygon: list[list[int]]) -> tuple[int, float]:
        path = tmp_path / "m.toml"
        vehicle = "spray_radius = 3.0\nspeed = 5.0\nmin_turn_radius = 3.0\nmax_lateral_accel = 9.0\n"
        path.write_text(f"[field]\npolygon = {polygon}\n[vehicle]\n{vehicle}")
        ring = load_mission(path).field.polygon
        return len(ring), Polygon(ring).area

    assert area(FIELD) == area(FIELD + [FIELD[0]]) == (7, pytest.approx(Polygon(FIELD).area))


def test_open_ring_drops_only_the_closing_and_repeated_vertices():
    assert open_ring([(0, 0), (0, 0), (4, 0), (4, 3), (0, 0)]) == ((0, 0), (4, 0), (4, 3))
    for bad, words in (
        ([(0, 0), (4, 0), (0, 0)], "only 2"),
        ([(0, 0), (1, 0), (2, 0), (3, 0)], "zero area"),
        ([(0, 0), (2, 2), (2, 0), (0, 2)], "Self-intersection"),
    ):
        with pytest.raises(RingError, match=words):
            open_ring(bad)
