"""plan / export / validate of a job split into sorties, as a user runs them."""

from __future__ import annotations

import json

import pytest

from gcs_planner.cli import main
from gcs_planner.formats.qgc_plan import load_plan
from tests.conftest import ROOT, split_pond_text


@pytest.fixture()
def job(tmp_path):
    """``split_pond_text()`` as a file."""
    path = tmp_path / "job.toml"
    path.write_text(split_pond_text())
    return path


def test_plan_out_writes_each_sortie_beside_the_whole_job(job, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", str(job), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # 6, not 4: each sortie's minutes as flown (ArduCopter's pace through the turns), within 2
    assert "sorties          6 (lower bound 4)" in text and "L/ha" in text
    report = json.loads((out / "report.json").read_text())
    assert report["sortie_count"] == len(report["sorties"]) == 6
    assert report["litres_total"] == pytest.approx(sum(s["litres"] for s in report["sorties"]))
    assert report["sprayed_ha"] == pytest.approx(report["litres_total"] / 10.0)
    assert sum(p["litres"] for p in report["litres_passes"]) == pytest.approx(report["litres_total"])
    for s in report["sorties"]:
        assert s["valid"] and s["litres"] <= 1.0 + 1e-9 and s["flight_time_s"] <= 120.0
        plan = load_plan((out / f"{s['file']}.plan").read_text(), s["file"])
        assert len(plan.mission) == s["mission_items"] <= 650
        assert (out / f"{s['file']}.waypoints").exists()
    assert (out / "mission.plan").exists()  # the whole job fits 650 items here: written too


def test_export_sortie_writes_that_sortie(job, tmp_path, capsys):
    out = tmp_path / "s2.plan"
    assert main(["export", str(job), "--sortie", "2", "--format", "plan", "-o", str(out)]) == 0
    assert "sortie_02" in capsys.readouterr().out
    assert load_plan(out.read_text(), str(out)).mission
    assert main(["export", str(job), "--sortie", "9", "--format", "plan", "-o", str(out)]) == 2
    assert "--sortie" in capsys.readouterr().err


def test_validate_checks_every_sortie(job, capsys):
    assert main(["validate", str(job), "--json"]) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["valid"] and len(body["sorties"]) == 6
    assert all(s["valid"] and s["mission_items"] > 0 for s in body["sorties"])


def test_export_sortie_without_a_tank_is_an_input_error(tmp_path, capsys):
    out = tmp_path / "s.plan"
    assert main(["export", str(ROOT / "missions" / "pond.toml"), "--sortie", "1", "--format", "plan", "-o", str(out)])
    assert "tank_l" in capsys.readouterr().err and not out.exists()


def test_a_sortie_the_validator_rejects_is_never_written(job, tmp_path, capsys, monkeypatch):
    import gcs_planner.mission.sorties as sorties
    from gcs_planner.mission.validate import Finding

    real = sorties.validate_bundle
    calls = []

    def second_fails(bundle, checks):
        calls.append(bundle)
        found = real(bundle, checks)
        return found + [Finding("test", None, "mission", "rejected on purpose")] if len(calls) == 2 else found

    monkeypatch.setattr(sorties, "validate_bundle", second_fails)
    out = tmp_path / "out"
    assert main(["plan", str(job), "--out", str(out), "--force"]) == 1
    assert "sortie_02" in capsys.readouterr().err
    assert (out / "sortie_01.plan").exists() and not (out / "sortie_02.plan").exists()
    assert not (out / "sortie_02.waypoints").exists()
    report = json.loads((out / "report.json").read_text())
    assert [s["valid"] for s in report["sorties"]] == [True, False, True, True, True, True]
