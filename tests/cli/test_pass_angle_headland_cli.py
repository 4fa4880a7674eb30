"""The issue 14 keys and flag from the command line: pass_angle_deg "auto", --pass-angle, headland, overlap."""

import json

import pytest

from gcs_planner.cli import main
from gcs_planner.corpus import random_field
from gcs_planner.spec.parse import parse_mission
from tests.cli.test_cli import BASE
from tests.conftest import MISSIONS, run_cli

RECT = str(MISSIONS / "coverage" / "rect_60x40.toml")
U_FIELD = "polygon = [[0, 0], [40, 0], [40, 40], [22, 40], [22, 5], [18, 5], [18, 40], [0, 40]]"
WAIST = BASE.replace("polygon = [[0, 0], [20, 0], [20, 30], [0, 30]]", U_FIELD + "\nheadland_passes = 2")
BAD = {
    "headland_waist": (WAIST, "[field] headland_passes", "2 separate areas"),
    "headland_waist_auto": (
        WAIST.replace("[vehicle]", 'pass_angle_deg = "auto"\n[vehicle]'),
        "[field] headland",
        "separate",
    ),
    "angle_word": (BASE.replace("[vehicle]", 'pass_angle_deg = "north"\n[vehicle]'), "[field] pass_angle_deg", "auto"),
    "headland_negative": (
        BASE.replace("[vehicle]", "headland_passes = -1\n[vehicle]"),
        "[field] headland_passes",
        ">= 0",
    ),
    "headland_fraction": (
        BASE.replace("[vehicle]", "headland_passes = 1.5\n[vehicle]"),
        "[field] headland_passes",
        "whole",
    ),
    "headland_order": (
        BASE.replace("[vehicle]", 'headland_order = "middle"\n[vehicle]'),
        "[field] headland_order",
        "first",
    ),
    "overlap_high": (BASE + "swath_overlap_pct = 60\n", "[vehicle] swath_overlap_pct", "<= 50"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_values_are_one_line_naming_file_key_and_form_exit_2(case, tmp_path, capsys):
    text, key, form = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and key in lines[0] and form in lines[0]
    assert not (tmp_path / "out").exists()


def test_the_keys_parse_and_default_to_the_paper_behaviour():
    import tomllib

    spec = parse_mission(tomllib.loads(BASE))
    assert (spec.field.pass_angle_deg, spec.field.headland_passes, spec.field.headland_order) == (90.0, 0, "last")
    assert spec.vehicle.swath_overlap_pct == 0.0
    p = spec.problem()
    assert p.pass_spacing_m == 4.0 and p.pass_region() is p.field and p.angle_choice is None
    auto = parse_mission(tomllib.loads(BASE.replace("[vehicle]", 'pass_angle_deg = "auto"\n[vehicle]')))
    assert auto.field.pass_angle_deg == "auto" and auto.problem().angle_choice is not None


def test_pass_angle_flag_reports_the_chosen_angle_and_the_default_estimate(capsys):
    assert main(["plan", RECT, "--json", "--pass-angle", "auto"]) == 0
    report = json.loads(capsys.readouterr().out)
    auto = report["pass_angle_auto"]
    assert report["pass_angle_deg"] == auto["chosen_deg"] == 0.0  # 60 m passes, not 40 m ones
    assert auto["default_deg"] == 90.0 and auto["estimated_time_s"] < auto["default_estimated_time_s"]
    assert auto["estimated_passes"] == report["pass_count"] < auto["default_estimated_passes"]
    assert report["headland_rounds"] == 1 and report["headland_notes"] == []
    assert main(["plan", RECT, "--pass-angle", "auto"]) == 0
    text = capsys.readouterr().out
    assert "pass angle       0.0 deg (auto: about" in text and "90 deg: about" in text
    assert "headland         1 round(s) flown" in text
    assert main(["plan", RECT, "--json", "--pass-angle", "30"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["pass_angle_deg"] == pytest.approx(30.0) and "pass_angle_auto" not in report


@pytest.mark.parametrize("value", ["north", "400", "nan"])
def test_a_bad_pass_angle_flag_is_one_line_exit_2(value, tmp_path, capsys):
    assert main(["plan", RECT, "--pass-angle", value, "--out", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--pass-angle" in lines[0] and '"auto"' in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_the_command_as_a_user_runs_it():
    r = run_cli("plan", RECT, "--pass-angle", "auto")
    assert r.returncode == 0, r.stderr
    assert "passes           10," in r.stdout and "pass angle       0.0 deg (auto:" in r.stdout
    assert "15 passes" in r.stdout


def test_a_field_with_holes_is_told_they_get_no_rounds_of_their_own(tmp_path, capsys):
    rf = random_field(3, "holed", "isolated")
    for name, text in rf.side_files.items():
        (tmp_path / name).write_text(text)
    path = tmp_path / "holed.toml"
    capacity = "mission_capacity = 100000\nfence_capacity = 100000\nmax_fence_vertices = 100000\n"
    path.write_text(rf.toml.replace("[field]", capacity + "[field]\nheadland_passes = 1", 1))
    code = main(["plan", str(path), "--json", "--force"])
    report = json.loads(capsys.readouterr().out.splitlines()[0])
    assert code in (0, 1) and report.get("headland_rounds") is not None, report
    assert any("holes get no headland rounds" in n for n in report["headland_notes"])
