"""A corpus of bad and implausible mission files, every key: exit 2 with one line and nothing written,
or a plan with the right warning; never a traceback.

Each case is a small edit of one plausible mission, run through ``main`` in-process.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.geo import LocalFrame

ORIGIN = {"lat": 47.3977, "lon": 8.5456, "alt": 488.0}
FRAME = LocalFrame(ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])

BASE: dict[str, Any] = {
    "mission": {"origin": dict(ORIGIN)},
    "field": {"polygon": [[0, 0], [20, 0], [20, 30], [0, 30]]},
    "vehicle": {"spray_radius": 2.0, "speed": 4.0, "min_turn_radius": 2.0, "max_lateral_accel": 8.0},
    "obstacles": [{"name": "D1", "center": [10, 15], "radius": 1.0}],
}


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def to_toml(data: dict[str, Any]) -> str:
    """A minimal TOML writer: top-level values, then tables (sub-tables inline), then arrays of tables."""

    def is_tables(v: Any) -> bool:
        return isinstance(v, list) and all(isinstance(t, dict) for t in v)

    out = [f"{k} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict) and not is_tables(v)]
    for k, v in data.items():
        if isinstance(v, dict):
            out += [f"[{k}]"] + [f"{kk} = {_value(vv)}" for kk, vv in v.items()]
    for k, v in data.items():
        if is_tables(v):
            for t in v:
                out += [f"[[{k}]]"] + [f"{kk} = {_value(vv)}" for kk, vv in t.items()]
    return "\n".join(out) + "\n"


def _ring(xy: list[list[float]], swap: bool = False) -> list[list[float]]:
    ll = FRAME.to_geo(np.array(xy + [xy[0]]))
    return [[float(lat), float(lon)] if swap else [float(lon), float(lat)] for lat, lon in ll]


FIELD_XY = [[0, 0], [40, 0], [40, 30], [0, 30]]


def _geojson(ring: Any = None, extra: list[Any] | None = None, geometry: Any = None) -> str:
    geom = geometry or {"type": "Polygon", "coordinates": [ring if ring is not None else _ring(FIELD_XY)]}
    feats = [{"type": "Feature", "properties": {"role": "field"}, "geometry": geom}] + (extra or [])
    return json.dumps({"type": "FeatureCollection", "features": feats})


def _kml(coords: str, extra: str = "") -> str:
    return (
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
        f"<Placemark><name>field</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{coords}"
        f"</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>{extra}</Document></kml>"
    )


KML_FIELD = " ".join(f"{lon},{lat},0" for lon, lat in _ring(FIELD_XY))


def _point(name: str, xy: list[float], radius: Any) -> dict[str, Any]:
    ((lat, lon),) = FRAME.to_geo(np.array([xy]))
    props = {"name": name} if radius is None else {"name": name, "radius": radius}
    return {"type": "Feature", "properties": props, "geometry": {"type": "Point", "coordinates": [lon, lat]}}


Edit = Callable[[dict[str, Any]], Any]


def setk(path: str, value: Any) -> Edit:
    """Set ``a.b.c`` (creating tables), or delete it when ``value`` is DELETE."""

    def edit(d: dict[str, Any]) -> None:
        *head, last = path.split(".")
        t = d
        for h in head:
            t = t[int(h)] if isinstance(t, list) else t.setdefault(h, {})
        if value is DELETE:
            del t[last]
        else:
            t[last] = value

    return edit


DELETE = object()


def field_file(kind: str, text: str, origin: bool = True) -> Edit:
    """The field from a file next to the mission (``kind``: geojson or kml); with or without an origin."""

    def edit(d: dict[str, Any]) -> dict[str, str]:
        d["field"] = {kind: f"f.{kind}"}
        d["obstacles"] = []
        if not origin:
            d["mission"].pop("origin")
        return {f"f.{kind}": text}

    return edit


def several(*edits: Edit) -> Edit:
    def edit(d: dict[str, Any]) -> Any:
        files: dict[str, str] = {}
        for e in edits:
            files.update(e(d) or {})
        return files

    return edit


def raw(text: str | bytes) -> Edit:
    def edit(d: dict[str, Any]) -> Any:
        return {"__raw__": text}

    return edit


HUGE, TINY = 1e308, 1e-300
NAN, INF = float("nan"), float("inf")
WUHAN = [114.3546, 30.5728]  # lon, lat

# case -> (edit, the key the one-line error names)
ERRORS: dict[str, tuple[Edit, str]] = {
    # [vehicle]
    "spray_radius_missing": (setk("vehicle.spray_radius", DELETE), "[vehicle] spray_radius"),
    "spray_radius_string": (setk("vehicle.spray_radius", "2"), "[vehicle] spray_radius"),
    "spray_radius_zero": (setk("vehicle.spray_radius", 0.0), "[vehicle] spray_radius"),
    "spray_radius_negative": (setk("vehicle.spray_radius", -1.0), "[vehicle] spray_radius"),
    "spray_radius_nan": (setk("vehicle.spray_radius", NAN), "[vehicle] spray_radius"),
    "spray_radius_huge": (setk("vehicle.spray_radius", HUGE), "[vehicle] spray_radius"),
    "spray_radius_tiny_too_many_passes": (setk("vehicle.spray_radius", 1e-4), "[vehicle] spray_radius"),
    "speed_missing": (setk("vehicle.speed", DELETE), "[vehicle] speed"),
    "speed_boolean": (setk("vehicle.speed", True), "[vehicle] speed"),
    "speed_inf": (setk("vehicle.speed", INF), "[vehicle] speed"),
    "speed_1e308": (setk("vehicle.speed", HUGE), "[vehicle] speed"),
    "speed_negative": (setk("vehicle.speed", -4.0), "[vehicle] speed"),
    "speed_tiny": (setk("vehicle.speed", TINY), "[vehicle] speed"),
    "min_turn_radius_zero": (setk("vehicle.min_turn_radius", 0), "[vehicle] min_turn_radius"),
    "min_turn_radius_with_unit": (setk("vehicle.min_turn_radius", "2 m"), "[vehicle] min_turn_radius"),
    "min_turn_radius_huge": (setk("vehicle.min_turn_radius", 1e9), "[vehicle] min_turn_radius"),
    "safety_distance_negative": (setk("vehicle.safety_distance", -1.0), "[vehicle] safety_distance"),
    "altitude_zero": (setk("vehicle.altitude", 0), "[vehicle] altitude"),
    "altitude_nan": (setk("vehicle.altitude", NAN), "[vehicle] altitude"),
    "max_lateral_accel_zero": (setk("vehicle.max_lateral_accel", 0.0), "[vehicle] max_lateral_accel"),
    "max_lateral_accel_tiny_turn_radius_huge": (
        setk("vehicle.max_lateral_accel", 1e-3),
        "[vehicle] max_lateral_accel",
    ),
    "max_accel_minus_inf": (setk("vehicle.max_accel", -INF), "[vehicle] max_accel"),
    "tracking_margin_array": (setk("vehicle.tracking_margin_m", [1]), "[vehicle] tracking_margin_m"),
    "max_altitude_zero": (setk("vehicle.max_altitude", 0), "[vehicle] max_altitude"),
    "pump_latency_negative": (setk("vehicle.pump_latency_s", -0.1), "[vehicle] pump_latency_s"),
    "pump_latency_huge": (setk("vehicle.pump_latency_s", 1e6), "[vehicle] pump_latency_s"),
    "min_spray_segment_string": (setk("vehicle.min_spray_segment_m", "1"), "[vehicle] min_spray_segment_m"),
    "spray_output_servo_and_relay": (setk("vehicle.spray_output", {"servo": 9, "relay": 0}), "spray_output"),
    "spray_output_pwm_out_of_range": (
        setk("vehicle.spray_output", {"servo": 9, "on_pwm": 5000}),
        "[vehicle] spray_output.on_pwm",
    ),
    "spray_output_servo_zero": (setk("vehicle.spray_output", {"servo": 0}), "[vehicle] spray_output.servo"),
    "spray_output_pwm_without_servo": (setk("vehicle.spray_output", {"on_pwm": 1900}), "spray_output.servo"),
    "spray_output_unknown_key": (setk("vehicle.spray_output", {"colour": "red"}), "[vehicle] spray_output.colour"),
    "spray_output_not_a_table": (setk("vehicle.spray_output", 9), "[vehicle] spray_output"),
    "vehicle_unknown_key": (setk("vehicle.sped", 4.0), "[vehicle] sped"),
    "vehicle_missing": (setk("vehicle", DELETE), "vehicle"),
    "vehicle_not_a_table": (setk("vehicle", 3), "vehicle"),
    # [field]
    "field_missing": (setk("field", DELETE), "field"),
    "field_polygon_and_geojson": (setk("field.geojson", "f.geojson"), "[field]"),
    "field_two_points": (setk("field.polygon", [[0, 0], [1, 1]]), "[field] polygon"),
    "field_point_string": (setk("field.polygon", [[0, 0], [20, "0"], [20, 30]]), "[field] polygon[1]"),
    "field_point_nan": (setk("field.polygon", [[0, 0], [20, NAN], [20, 30]]), "[field] polygon[1]"),
    "field_self_intersecting": (setk("field.polygon", [[0, 0], [20, 30], [20, 0], [0, 30]]), "[field] polygon"),
    "field_zero_area": (setk("field.polygon", [[0, 0], [10, 0], [20, 0]]), "[field] polygon"),
    "field_10000_km": (setk("field.polygon", [[0, 0], [1e7, 0], [1e7, 1e7], [0, 1e7]]), "[field] polygon"),
    "field_coordinates_absurd": (setk("field.polygon", [[0, 0], [1e30, 0], [0, 1e30]]), "[field] polygon[1]"),
    "field_far_from_origin": (
        setk("field.polygon", [[1e6, 0], [1e6 + 20, 0], [1e6 + 20, 30], [1e6, 30]]),
        "[field] polygon",
    ),
    "pass_angle_word": (setk("field.pass_angle_deg", "north"), "[field] pass_angle_deg"),
    "pass_angle_huge": (setk("field.pass_angle_deg", 1e9), "[field] pass_angle_deg"),
    "margin_negative": (setk("field.margin", -1.0), "[field] margin"),
    "margin_inf": (setk("field.margin", INF), "[field] margin"),
    "field_unknown_key": (setk("field.polgon", [[0, 0]]), "[field] polgon"),
    # [[obstacles]]
    "obstacle_radius_zero": (setk("obstacles.0.radius", 0.0), "obstacles[0].radius"),
    "obstacle_radius_negative": (setk("obstacles.0.radius", -1.0), "obstacles[0].radius"),
    "obstacle_radius_nan": (setk("obstacles.0.radius", NAN), "obstacles[0].radius"),
    "obstacle_radius_huge": (setk("obstacles.0.radius", 1e12), "obstacles[0].radius"),
    "obstacle_center_missing": (setk("obstacles.0.center", DELETE), "obstacles[0].center"),
    "obstacle_center_three_numbers": (setk("obstacles.0.center", [1, 2, 3]), "obstacles[0].center"),
    "obstacle_name_number": (setk("obstacles.0.name", 5), "obstacles[0].name"),
    "obstacle_duplicate_name": (
        setk("obstacles", [{"name": "a", "center": [5, 5], "radius": 1}, {"name": "a", "center": [9, 9], "radius": 1}]),
        "obstacles[1].name",
    ),
    "obstacle_unknown_key": (setk("obstacles.0.size", 1.0), "obstacles[0].size"),
    "obstacles_not_an_array": (setk("obstacles", 3), "obstacles"),
    "obstacle_covers_the_field": (setk("obstacles.0.radius", 40.0), "[[obstacles]] 'D1'"),
    # [mission]
    "origin_lat_91": (setk("mission.origin.lat", 91.0), "[mission] origin.lat"),
    "origin_lon_minus_181": (setk("mission.origin.lon", -181.0), "[mission] origin.lon"),
    "origin_lat_string": (setk("mission.origin.lat", "47.3977"), "[mission] origin.lat"),
    "origin_lat_missing": (setk("mission.origin.lat", DELETE), "[mission] origin.lat"),
    "origin_swapped_wuhan": (setk("mission.origin", {"lat": WUHAN[0], "lon": WUHAN[1]}), "lat and lon swapped"),
    "origin_unknown_key": (setk("mission.origin.altitude", 3.0), "[mission] origin.altitude"),
    "home_outside_flight_area": (setk("mission.home", [100.0, 100.0]), "[mission] home"),
    "home_just_outside_the_margin": (setk("mission.home", [-4.5, -4.5]), "[mission] home"),
    "home_nan": (setk("mission.home", [NAN, 0.0]), "[mission] home"),
    "autopilot_unknown": (setk("mission.autopilot", "betaflight"), "[mission] autopilot"),
    "chord_tolerance_zero": (setk("mission.chord_tolerance_m", 0.0), "[mission] chord_tolerance_m"),
    "waypoint_spacing_negative": (setk("mission.min_waypoint_spacing_m", -1.0), "[mission] min_waypoint_spacing_m"),
    "arc_mode_unknown": (setk("mission.arc_mode", "spline"), "[mission] arc_mode"),
    "end_unknown": (setk("mission.end", "hover"), "[mission] end"),
    "mission_capacity_zero": (setk("mission.mission_capacity", 0), "[mission] mission_capacity"),
    "mission_capacity_fraction": (setk("mission.mission_capacity", 1.5), "[mission] mission_capacity"),
    "px4_without_spray_output": (setk("mission.autopilot", "px4"), "[vehicle] spray_output"),
    # [planner]
    "method_unknown": (setk("planner.method", "magic"), "[planner] method"),
    "search_unknown": (setk("planner.search", "annealing"), "[planner] search"),
    "turning_unknown": (setk("planner.turning", "loop"), "[planner] turning"),
    "spray_control_unknown": (setk("planner.spray_control", "boom"), "[planner] spray_control"),
    "normalization_unknown": (setk("planner.normalization", "minmax"), "[planner] normalization"),
    "weights_both_zero": (setk("planner.weights", {"length": 0, "overlap_skip": 0}), "[planner] weights"),
    "weights_negative": (setk("planner.weights", {"length": -1}), "[planner] weights.length"),
    "ga_mutation_over_one": (setk("planner.ga", {"mutation": 1.5}), "[planner] ga.mutation"),
    "ga_population_one": (setk("planner.ga", {"population": 1}), "[planner] ga.population"),
    "ga_population_huge": (setk("planner.ga", {"population": 10**9}), "[planner] ga.population"),
    "ga_elite_too_many": (setk("planner.ga", {"elite": 100}), "[planner] ga.elite"),
    "ga_seed_negative": (setk("planner.ga", {"seed": -1}), "[planner] ga.seed"),
    "planner_not_a_table": (setk("planner", "fast"), "planner"),
    # the file itself
    "schema_2": (setk("schema", 2), "schema"),
    "top_level_typo": (setk("feild", {}), "feild"),
    "not_toml": (raw("[field\npolygon = 3"), "file"),
    "not_utf8": (raw(b"\xff\xfe[field]\n"), "file"),
    "empty_file": (raw(""), "field"),
    # GeoJSON / KML fields
    "geojson_missing_file": (setk("field", {"geojson": "nowhere.geojson"}), "[field] geojson"),
    "geojson_not_a_string": (setk("field", {"geojson": 5}), "[field] geojson"),
    "geojson_not_json": (field_file("geojson", "{not json"), "file"),
    "geojson_a_list": (field_file("geojson", "[]"), "features[0]"),
    "geojson_no_field": (field_file("geojson", json.dumps({"type": "FeatureCollection", "features": []})), "features"),
    "geojson_lat_lon_swapped_out_of_range": (
        field_file("geojson", _geojson([[30.57, 114.35], [30.58, 114.35], [30.58, 114.36], [30.57, 114.35]])),
        "features[0].geometry",
    ),
    # an unclosed triangle is a field now (rings need not repeat their first vertex); two distinct points are not
    "geojson_ring_of_two_distinct_points": (
        field_file("geojson", _geojson(_ring(FIELD_XY)[:2] + _ring(FIELD_XY)[:1])),
        "features[0].geometry",
    ),
    "geojson_position_nan": (field_file("geojson", _geojson([[NAN, 47.0]] + _ring(FIELD_XY)[1:])), "geometry"),
    "geojson_properties_a_list": (
        field_file("geojson", json.dumps({"type": "Feature", "properties": [], "geometry": None})),
        "features[0]",
    ),
    "geojson_obstacle_radius_negative": (
        field_file("geojson", _geojson(extra=[_point("pole", [10, 10], -1)])),
        "features[1].properties.radius",
    ),
    "geojson_obstacle_radius_missing": (
        field_file("geojson", _geojson(extra=[_point("pole", [10, 10], None)])),
        "features[1].properties.radius",
    ),
    "geojson_multipolygon_empty": (
        field_file("geojson", _geojson(geometry={"type": "MultiPolygon", "coordinates": []})),
        "features[0].geometry",
    ),
    "geojson_two_parts": (
        field_file(
            "geojson",
            _geojson(
                geometry={
                    "type": "MultiPolygon",
                    "coordinates": [[_ring(FIELD_XY)], [_ring([[100, 0], [120, 0], [120, 20], [100, 20]])]],
                }
            ),
        ),
        "[field] geojson",
    ),
    "geojson_origin_swapped": (
        several(
            field_file("geojson", _geojson()), setk("mission.origin", {"lat": ORIGIN["lon"], "lon": ORIGIN["lat"]})
        ),
        "[field] geojson",
    ),
    "geojson_positions_swapped_somalia": (
        field_file("geojson", _geojson(_ring(FIELD_XY, swap=True))),
        "[field] geojson",
    ),
    "kml_not_xml": (field_file("kml", "<kml><Placemark>"), "file"),
    "kml_no_polygon": (field_file("kml", '<kml xmlns="http://www.opengis.net/kml/2.2"><Document/></kml>'), "Placemark"),
    "kml_coordinates_words": (field_file("kml", _kml("east,north,0 a,b,0 c,d,0 e,f,0")), "Placemark[0]"),
    "kml_latitude_out_of_range": (field_file("kml", _kml("8.5,95,0 8.6,95,0 8.6,96,0 8.5,95,0")), "Placemark[0]"),
    "kml_point_words": (
        field_file(
            "kml",
            _kml(
                KML_FIELD,
                "<Placemark><name>t</name><ExtendedData><Data name='radius'><value>1</value></Data></ExtendedData>"
                "<Point><coordinates>x,y</coordinates></Point></Placemark>",
            ),
        ),
        "Placemark[1]",
    ),
}

# case -> (edit, the key the warning names, a word of the warning)
WARNINGS: dict[str, tuple[Edit, str, str]] = {
    "speed_in_km_h": (
        several(setk("vehicle.speed", 21.6), setk("vehicle.max_lateral_accel", DELETE), setk("field.margin", 60.0)),
        "[vehicle] speed",
        "km/h",
    ),
    "turn_needs_over_half_g": (setk("vehicle.max_lateral_accel", DELETE), "[vehicle] speed", "0.82 g"),
    "tree_radius_in_km": (setk("obstacles.0.radius", 0.0035), "obstacles[0].radius", "km"),
    "swath_wider_than_field": (setk("vehicle.spray_radius", 50.0), "[vehicle] spray_radius", "wider than the field"),
    "field_in_km": (
        several(setk("field.polygon", [[0, 0], [0.3, 0], [0.3, 0.4], [0, 0.4]]), setk("obstacles", [])),
        "[field] polygon",
        "km",
    ),
    "field_tiny": (
        several(setk("field.polygon", [[0, 0], [8, 0], [8, 10], [0, 10]]), setk("obstacles", [])),
        "[field] polygon",
        "under 100 m^2",
    ),
    "field_over_10_km2": (
        several(
            setk("field.polygon", [[0, 0], [4000, 0], [4000, 3000], [0, 3000]]),
            setk("vehicle.spray_radius", 50.0),
            setk("vehicle.min_turn_radius", 50.0),
            setk("obstacles", []),
            setk("planner.spray_control", "pass"),  # section control's 0.25 m steps take 25 s on 12 km^2
            setk("mission.mission_capacity", 100000),  # one mission of 1,273 items: sorties are another issue
        ),
        "[field] polygon",
        "km^2",
    ),
    "geojson_obstacle_radius_in_km": (
        field_file("geojson", _geojson(extra=[_point("pole", [20, 15], 0.002)])),
        "[field] geojson pole",
        "km",
    ),
}


def _write(tmp_path: Path, edit: Edit) -> Path:
    data = copy.deepcopy(BASE)
    files = edit(data) or {}
    path = tmp_path / "m.toml"
    text = files.pop("__raw__", None)
    if text is None:
        path.write_text(to_toml(data))
    elif isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    for name, body in files.items():
        (tmp_path / name).write_text(body)
    return path


def test_the_corpus_is_big_enough():
    assert len(ERRORS) + len(WARNINGS) >= 60


def test_the_base_mission_plans_without_warnings(tmp_path, capsys):
    assert main(["plan", str(_write(tmp_path, lambda d: None)), "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and json.loads(captured.out)["warnings"] == []


@pytest.mark.parametrize("case", sorted(ERRORS))
def test_bad_mission_is_one_line_exit_2_nothing_written(case, tmp_path, capsys):
    edit, key = ERRORS[case]
    path = _write(tmp_path, edit)
    out = tmp_path / "out"
    code = main(["plan", str(path), "--out", str(out)])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured
    assert len(lines) == 1 and lines[0].startswith("gcs-plan: error: "), lines
    named = [str(path)] + [str(f) for f in tmp_path.glob("f.*")]  # the mission, or the field file at fault
    assert any(f"{n}: " in lines[0] for n in named) and key in lines[0], lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out.exists(), "nothing is written for a bad mission"


@pytest.mark.parametrize("case", sorted(WARNINGS))
def test_implausible_mission_plans_with_the_warning(case, tmp_path, capsys):
    edit, key, word = WARNINGS[case]
    path = _write(tmp_path, edit)
    code = main(["plan", str(path), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    lines = captured.err.strip().splitlines()
    assert lines and all(line.startswith("gcs-plan: warning: ") for line in lines), lines
    assert any(key in line and word in line for line in lines), lines
    report = json.loads(captured.out)
    assert any(w["key"] == key and word in w["message"] for w in report["warnings"]), report["warnings"]


def test_json_errors_are_an_object_on_stdout(tmp_path, capsys):
    path = _write(tmp_path, setk("vehicle.speed", HUGE))
    assert main(["plan", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    body = json.loads(captured.out)
    assert body["ok"] is False and body["exit_code"] == 2 and body["key"] == "[vehicle] speed"
    assert body["source"] == str(path) and "1e+308" in body["problem"]
    assert len(captured.err.strip().splitlines()) == 1


def test_the_10000_km_field_names_the_limit(tmp_path, capsys):
    path = _write(tmp_path, ERRORS["field_10000_km"][0])
    assert main(["plan", str(path)]) == 2
    assert "100 km^2 limit" in capsys.readouterr().err


def test_swapped_lat_lon_is_named_as_such(tmp_path, capsys):
    for case, words in (
        ("geojson_origin_swapped", "the origin or the field has lat and lon swapped"),
        ("geojson_positions_swapped_somalia", "the origin or the field has lat and lon swapped"),
        ("geojson_lat_lon_swapped_out_of_range", "looks like [lat, lon]"),
    ):
        folder = tmp_path / case
        folder.mkdir()
        assert main(["plan", str(_write(folder, ERRORS[case][0]))]) == 2
        assert words in capsys.readouterr().err, case


def test_home_outside_the_flight_area_says_so(tmp_path, capsys):
    path = _write(tmp_path, ERRORS["home_just_outside_the_margin"][0])
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert "outside the flight area" in err and "turning" not in err
