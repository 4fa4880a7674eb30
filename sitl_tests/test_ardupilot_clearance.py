"""The paper mission flown on ArduCopter SITL with default settings keeps the tracking margin from every
zone (flown clearance measured from GLOBAL_POSITION_INT). Runs when ARDUPILOT_SITL names the binary."""

from __future__ import annotations

import json
import os

import pytest

from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from gcs_planner.track import zone_clearance
from sitl_tests.ardupilot import ROOT, fly_uploaded_mission, gcs, run_sitl

pytestmark = pytest.mark.skipif(
    not os.environ.get("ARDUPILOT_SITL"),
    reason="ARDUPILOT_SITL is not set (path to an ArduCopter SITL binary): skipping the real SITL flight",
)


def test_paper_mission_flown_on_arducopter_keeps_the_tracking_margin():
    mission = ROOT / "missions" / "paper_sec4_flight.toml"  # the paper's field with the default margins
    spec = load_mission(mission)
    bundle = plan_mission(spec).bundle
    assert bundle is not None
    home = (bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    with run_sitl(os.environ["ARDUPILOT_SITL"], home, speedup=10) as sitl:
        up = gcs("upload", str(mission), "--port", sitl.url, "--wait", "60", "--json")
        assert up.returncode == 0, up.stderr
        assert json.loads(up.stdout)["verified"]
        flight = fly_uploaded_mission(sitl.url, timeout_s=600)
    track = flight.track()
    assert len(track.t_s) > 500, "too few GLOBAL_POSITION_INT rows to judge the flight"
    flown = zone_clearance(track, spec)
    assert {c.zone for c in flown} == {o.name for o in spec.obstacles}
    margin = spec.vehicle.tracking_margin_m
    report = ", ".join(f"{c.zone} {c.clearance_m:.3f} m" for c in flown)
    assert all(c.clearance_m >= margin for c in flown), f"flown clearance below {margin} m: {report}"


def test_a_landing_mission_verifies_on_arducopter(tmp_path):
    # AP_Mission keeps only NAV_LAND's param1 and reads param4 back as +-1: the read-back must know it
    text = (ROOT / "missions" / "paper_sec4_flight.toml").read_text()
    mission = tmp_path / "landing.toml"
    mission.write_text(text.replace("[mission]\n", '[mission]\nend = "land"\n', 1))
    bundle = plan_mission(load_mission(mission)).bundle
    assert bundle is not None and bundle.mission[-1].command == 21  # MAV_CMD_NAV_LAND
    home = (bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    with run_sitl(os.environ["ARDUPILOT_SITL"], home, speedup=10) as sitl:
        up = gcs("upload", str(mission), "--port", sitl.url, "--wait", "60", "--json")
    assert up.returncode == 0, up.stderr
    assert json.loads(up.stdout)["verified"]
