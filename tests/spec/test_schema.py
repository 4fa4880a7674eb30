"""The schema is the one declaration of the mission-file keys: parser, defaults, messages and README follow it."""

from __future__ import annotations

import dataclasses
import json
import re

import pytest

from gcs_planner.cli import main
from gcs_planner.core.modes import Autopilot, Turning
from gcs_planner.core.route import TURNING
from gcs_planner.core.search import GeneticSearch
from gcs_planner.errors import InputError
from gcs_planner.mission.convert import SprayOutput
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.spec import FieldSpec, MissionSection, PlannerSpec, SpraySection, VehicleSpec, parse_mission
from gcs_planner.spec.schema import KEYS, REQUIRED, Kind, key, keys_of, reference_table, sections
from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()
DATACLASSES = {
    "field": FieldSpec,
    "vehicle": VehicleSpec,
    "mission": MissionSection,
    "planner": PlannerSpec,
    "planner.weights": PlannerSpec,
    "spray": SpraySection,
}
MINIMAL = {
    "field": {"polygon": [[0, 0], [20, 0], [20, 30], [0, 30]]},
    "vehicle": {"spray_radius": 2.0, "speed": 4.0, "min_turn_radius": 2.0, "max_lateral_accel": 8.0},
}


def test_readme_key_table_is_the_generated_one():
    m = re.search(r"<!-- keys:begin -->\n(.*?)\n<!-- keys:end -->", README, re.S)
    assert m, "the README has a generated key table between <!-- keys:begin --> and <!-- keys:end -->"
    assert m.group(1).strip() == reference_table(), "regenerate it: python -m gcs_planner.spec.schema"


def _toml_blocks() -> list[str]:
    return re.findall(r"```toml\n(.*?)```", README, re.S)


def test_the_readme_has_toml_examples():
    assert _toml_blocks()


@pytest.mark.parametrize("index", range(len(_toml_blocks())))
def test_every_readme_toml_example_plans(index, tmp_path, capsys):
    path = tmp_path / f"example{index}.toml"
    path.write_text(_toml_blocks()[index])
    assert main(["plan", str(path), "--json"]) == 0, capsys.readouterr().err
    report = json.loads(capsys.readouterr().out)
    assert report["pass_count"] > 0 and report["mission_items"] > 0


def test_every_readme_example_key_is_in_the_schema():
    import tomllib

    for block in _toml_blocks():
        data = tomllib.loads(block)
        for section, table in data.items():
            if isinstance(table, dict):
                for name in table:
                    key(section, name)  # KeyError if the README shows a key the schema does not know


@pytest.mark.parametrize("section", sorted(DATACLASSES))
def test_dataclass_defaults_come_from_the_schema(section):
    fields = {f.name: f for f in dataclasses.fields(DATACLASSES[section])}
    for k in keys_of(section):
        if not k.attr:
            continue
        assert k.attr in fields, f"{k.where} fills {k.attr}, which {DATACLASSES[section].__name__} lacks"
        f = fields[k.attr]
        if k.default is REQUIRED:
            assert f.default is dataclasses.MISSING, k.where
        else:
            assert f.default == k.default, k.where


def test_ga_and_spray_output_defaults_are_their_classes():
    ga = GeneticSearch()
    for k in keys_of("planner.ga"):
        assert getattr(ga, k.name) == k.default
    assert key("vehicle.spray_output", "on_pwm").default == SprayOutput().on_pwm
    assert key("vehicle.spray_output", "off_pwm").default == SprayOutput().off_pwm


def test_mode_choices_are_the_enums_the_code_uses():
    assert set(key("mission", "autopilot").choices) == set(PROFILES) == set(Autopilot)
    assert tuple(key("planner", "turning").choices) == TURNING == tuple(Turning)


def test_every_section_is_reachable_and_every_table_row_has_its_section():
    tables = {f"{k.section}.{k.name}".lstrip(".") for k in KEYS if k.kind in (Kind.TABLE, Kind.TABLES, Kind.PLACE)}
    assert set(sections()) - {""} <= tables


def test_pump_latency_and_min_spray_segment_are_accepted():
    spec = parse_mission(
        {**MINIMAL, "vehicle": {**MINIMAL["vehicle"], "pump_latency_s": 0.5, "min_spray_segment_m": 2}}
    )
    assert spec.vehicle.pump_latency_s == 0.5 and spec.vehicle.min_spray_segment_m == 2.0
    assert spec.spray_control().pump_latency_s == 0.5


@pytest.mark.parametrize("section", [s for s in sections() if s])
def test_unknown_key_message_lists_the_sections_keys(section):
    data = json.loads(json.dumps(MINIMAL))
    table = data
    for part in section.split("."):
        if part == "obstacles":
            data["obstacles"] = [{"center": [1, 1], "radius": 1}]
            table = data["obstacles"][0]
            break
        table = table.setdefault(part, {})
    if section == "mission.origin":
        table.update(lat=47.0, lon=8.0)
    if section == "vehicle.spray_output":
        table["servo"] = 9
    table["no_such_key"] = 1
    with pytest.raises(InputError, match="unknown key") as err:
        parse_mission(data)
    assert err.value.key.endswith("no_such_key")
    listed = err.value.problem.split("expected one of: ")[1].rstrip(")").split(", ")
    assert listed == sorted(k.name for k in keys_of(section))


def test_sortie_keys_fill_the_spec():
    spec = parse_mission(
        {
            **MINIMAL,
            "vehicle": {**MINIMAL["vehicle"], "tank_l": 20, "flight_time_min": 12, "reserve_l": 1, "reserve_min": 2},
            "spray": {"rate_l_ha": 10},
            "mission": {"refill": [1.0, 2.0]},
        }
    )
    assert spec.split_into_sorties and spec.mission.refill == (1.0, 2.0)
    limits = spec.sortie_limits(650)
    assert limits.litres == 19.0 and limits.flight_time_s == 600.0 and limits.items == 650
    assert spec.application().swath_m == 4.0 and spec.application().rate_l_ha == 10.0
    assert not parse_mission(MINIMAL).split_into_sorties


@pytest.mark.parametrize(
    "vehicle, spray, where",
    [
        ({"tank_l": 20}, {}, "[vehicle] tank_l"),
        ({"tank_l": 20, "reserve_l": 20}, {"rate_l_ha": 10}, "[vehicle] reserve_l"),
        ({"flight_time_min": 10, "reserve_min": 12}, {}, "[vehicle] reserve_min"),
        ({"tank_l": -1}, {"rate_l_ha": 10}, "[vehicle] tank_l"),
        ({}, {"rate_l_ha": 0}, "[spray] rate_l_ha"),
    ],
)
def test_bad_sortie_keys_name_the_key(vehicle, spray, where):
    data = {**MINIMAL, "vehicle": {**MINIMAL["vehicle"], **vehicle}, "spray": spray}
    with pytest.raises(InputError) as err:
        parse_mission(data)
    assert err.value.key == where
