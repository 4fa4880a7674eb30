"""AC_Sprayer values: flown through ArduPilot's own pump formula, they give the planned L/ha."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.mission.sprayer import sprayer_params
from tests.conftest import ROOT


def ardupilot_l_ha(values: dict[str, float], pump_max_l_min: float, swath_m: float, speed_m_s: float) -> float:
    """AC_Sprayer::update: pump output, then litres per hectare at that speed (0 under SPRAY_SPEED_MIN)."""
    cm_s = speed_m_s * 100.0
    if cm_s < values["SPRAY_SPEED_MIN"]:
        return 0.0
    pos = min(max(cm_s * values["SPRAY_PUMP_RATE"], 100.0 * values["SPRAY_PUMP_MIN"]), 10000.0)
    flow_l_s = pump_max_l_min * pos / 10000.0 / 60.0
    return flow_l_s / (swath_m * speed_m_s) * 10_000.0


@pytest.mark.parametrize(
    ("rate", "swath", "pump", "speeds", "pump_min"),
    [(10.0, 7.0, 6.0, (4.3, 6.0, 6.0), 0), (20.0, 5.0, 8.0, (2.0, 5.0, 5.5), 5), (80.0, 4.0, 30.0, (1.0, 3.0, 3.0), 0)],
)
def test_the_planned_rate_at_every_spraying_speed(rate, swath, pump, speeds, pump_min):
    p = sprayer_params(rate, swath, pump, speeds, pump_min)
    values = {n: v for n, v, _ in p.values()}
    assert p.problems == ()
    for v in np.linspace(speeds[0], speeds[2], 7):
        assert ardupilot_l_ha(values, pump, swath, float(v)) == pytest.approx(rate, rel=1e-3)
    assert values["SPRAY_SPEED_MIN"] <= 100.0 * speeds[0]
    assert p.flow_l_min == pytest.approx(rate * swath * speeds[1] * 60 / 10_000)


def test_a_pump_too_small_for_the_speed_is_a_problem():
    p = sprayer_params(40.0, 7.0, 6.0, (4.0, 6.0, 6.0))
    assert p.problems and "the pump saturates" in p.problems[0] and "10.08 L/min" in p.problems[0]


def test_a_pump_minimum_that_over_doses_at_the_slowest_speed_is_a_problem():
    p = sprayer_params(10.0, 7.0, 6.0, (1.0, 6.0, 6.0), pump_min_pct=20)
    assert p.problems and "SPRAY_PUMP_MIN 20 %" in p.problems[0]


def test_spinner_only_when_given_and_enable_first():
    assert [n for n, _, _ in sprayer_params(10, 5, 5, (3, 5, 5)).values()][0] == "SPRAY_ENABLE"
    assert "SPRAY_SPINNER" not in {n for n, _, _ in sprayer_params(10, 5, 5, (3, 5, 5)).values()}
    assert ("SPRAY_SPINNER", 1500.0, 4) in sprayer_params(10, 5, 5, (3, 5, 5), spinner_pwm=1500).values()


@pytest.mark.parametrize("bad", [dict(rate_l_ha=0), dict(pump_max_l_min=-1), dict(spray_speeds_m_s=(5, 3, 6))])
def test_bad_arguments_name_themselves(bad):
    args = dict(rate_l_ha=10.0, swath_m=5.0, pump_max_l_min=5.0, spray_speeds_m_s=(3.0, 5.0, 5.0)) | bad
    with pytest.raises(ValueError, match=next(iter(bad))):
        sprayer_params(**args)


def test_plan_prints_and_reports_the_parameters(tmp_path, capsys):
    path = tmp_path / "job.toml"
    path.write_text((ROOT / "missions" / "pond.toml").read_text() + "\n[spray]\nrate_l_ha = 10\npump_max_l_min = 4\n")
    assert main(["plan", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    sp = report["sprayer"]
    assert set(sp["params"]) == {"SPRAY_ENABLE", "SPRAY_PUMP_RATE", "SPRAY_SPEED_MIN", "SPRAY_PUMP_MIN"}
    assert sp["flow_l_min"] == pytest.approx(report["flow_l_s"] * 60.0)
    assert main(["plan", str(path)]) == 0
    assert "sprayer          SPRAY_ENABLE 1, SPRAY_PUMP_RATE" in capsys.readouterr().out
