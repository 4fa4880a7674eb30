"""PX4 pumps are actuators (MAV_CMD_DO_SET_ACTUATOR); PX4's mission parser takes no servo, relay or sprayer."""

import json

import pytest

from gcs_planner.cli import main
from tests.conftest import MISSIONS

PAPER = (MISSIONS / "paper_sec4_flight.toml").read_text()


def _mission(tmp_path, autopilot, spray_output):
    text = PAPER.replace("[mission]\n", f'[mission]\nautopilot = "{autopilot}"\n', 1)
    text = text.replace("[vehicle]\n", f"[vehicle]\nspray_output = {spray_output}\n", 1)
    path = tmp_path / "m.toml"
    path.write_text(text)
    return path


def test_px4_mission_with_an_actuator_plans_validates_and_switches_the_pump(tmp_path, capsys):
    path = _mission(tmp_path, "px4", "{ actuator = 2 }")
    out = tmp_path / "out"
    assert main(["plan", str(path), "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["validation"] == []
    plan = json.loads((out / "mission.plan").read_text())
    pump = [i for i in plan["mission"]["items"] if i.get("command") == 187]
    assert pump and {i["params"][1] for i in pump} == {1, -1}
    assert main(["validate", str(out / "mission.plan"), "--mission", str(path)]) == 0


@pytest.mark.parametrize("spray", ["{ servo = 9 }", "{ relay = 0 }"])
def test_px4_mission_with_a_servo_or_relay_is_refused_naming_the_actuator(tmp_path, capsys, spray):
    assert main(["plan", str(_mission(tmp_path, "px4", spray))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "spray_output" in err[0] and "actuator" in err[0]


def test_an_actuator_on_ardupilot_is_refused(tmp_path, capsys):
    assert main(["plan", str(_mission(tmp_path, "ardupilot", "{ actuator = 1 }"))]) == 2
    assert "PX4 way" in capsys.readouterr().err
