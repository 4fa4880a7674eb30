"""QGC .plan and WPL 110: round trips, and two independent readers (MAVSDK, pymavlink)."""

import math
from dataclasses import replace

import pytest
from pymavlink import mavwp

from gcs_planner.errors import InputError
from gcs_planner.formats.qgc_plan import dump_plan, load_plan
from gcs_planner.formats.waypoints import dump_waypoints, load_waypoints
from gcs_planner.mission.items import Cmd, Frame
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS
from tests.mavsdk_peer import mavsdk_ground_station_with_fake_autopilot


def _bundle(name="paper_sec4", autopilot=None):
    spec = load_mission(MISSIONS / f"{name}.toml")
    if autopilot == "px4":
        from gcs_planner.mission.convert import SprayOutput

        spec = replace(
            spec,
            mission=replace(spec.mission, autopilot="px4"),
            vehicle=replace(spec.vehicle, spray=SprayOutput("actuator", 1)),
        )
    return plan_mission(spec).bundle


def _same(a, b, tol=0.0):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.same_as(y, tol), (x, y)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_plan_round_trip(autopilot):
    b = _bundle(autopilot=autopilot)
    back = load_plan(dump_plan(b))
    assert back.profile.name == autopilot
    _same(b.mission, back.mission)
    _same(b.fence, back.fence)
    _same(b.rally, back.rally)
    assert (back.home_lat_deg, back.home_lon_deg, back.home_alt_m) == (b.home_lat_deg, b.home_lon_deg, b.home_alt_m)


def test_plan_has_the_qgc_keys():
    import json

    doc = json.loads(dump_plan(_bundle()))
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    m = doc["mission"]
    assert m["version"] == 2 and m["firmwareType"] == 3 and m["vehicleType"] == 2
    assert {"cruiseSpeed", "hoverSpeed", "plannedHomePosition", "items"} <= set(m)
    for it in m["items"]:
        assert it["type"] == "SimpleItem" and len(it["params"]) == 7
        assert {
            "AltitudeMode",
            "Altitude",
            "AMSLAltAboveTerrain",
            "autoContinue",
            "command",
            "frame",
            "doJumpId",
        } <= set(it)
    fence = doc["geoFence"]
    assert fence["version"] == 2 and fence["polygons"][0]["inclusion"] is True
    assert all(c["inclusion"] is False and c["version"] == 1 for c in fence["circles"])
    assert doc["rallyPoints"]["version"] == 2 and len(doc["rallyPoints"]["points"]) == 1


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_mavsdk_imports_the_plan_with_the_same_items(autopilot, tmp_path):
    b = _bundle(autopilot=autopilot)
    path = tmp_path / "mission.plan"
    path.write_text(dump_plan(b))
    with mavsdk_ground_station_with_fake_autopilot(PROFILES[autopilot].autopilot_id) as mission_raw:
        data = mission_raw.import_qgroundcontrol_mission(str(path))
    ours = [b.mission, b.fence, b.rally]
    theirs = [data.mission_items, data.geofence_items, data.rally_items]
    for mine, other in zip(ours, theirs):
        assert len(mine) == len(other)
        for it, m in zip(mine, other):
            frame = m.frame
            if autopilot == "ardupilot" and it.mission_type == 0 and it.seq == 0:
                # MAVSDK writes the planned home as MAV_FRAME_GLOBAL_INT (5), the int-coded alias of
                # MAV_FRAME_GLOBAL (0) that ArduPilot itself reports for item 0: the one normalisation
                assert (it.frame, frame) == (Frame.GLOBAL, Frame.GLOBAL_INT)
                frame = it.frame
            got = (m.seq, frame, m.command, m.current, m.autocontinue, m.x, m.y, m.mission_type)
            assert got == (it.seq, it.frame, it.command, it.current, it.autocontinue, it.x, it.y, it.mission_type)
            for a, c in zip(
                (it.param1, it.param2, it.param3, it.param4, it.z), (m.param1, m.param2, m.param3, m.param4, m.z)
            ):
                assert (math.isnan(a) and math.isnan(c)) or a == pytest.approx(c, rel=1e-6, abs=1e-6)


def test_waypoints_round_trip_and_pymavlink_reads_the_same_items(tmp_path):
    b = _bundle()
    text = dump_waypoints(b)
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110" and all(len(ln.split("\t")) == 12 for ln in lines[1:])
    back = load_waypoints(text, PROFILES["ardupilot"])
    _same(b.mission, back.mission)
    path = tmp_path / "m.waypoints"
    path.write_text(text)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(b.mission)
    for it in b.mission:
        w = loader.wp(it.seq)
        assert (w.seq, w.frame, w.command, w.current, w.autocontinue) == (
            it.seq,
            it.frame,
            it.command,
            it.current,
            it.autocontinue,
        )
        if it.frame != Frame.MISSION:
            assert round(w.x * 1e7) == it.x and round(w.y * 1e7) == it.y
        assert w.z == pytest.approx(it.z) and w.param1 == pytest.approx(it.param1)
    assert loader.wp(0).command == Cmd.NAV_WAYPOINT and loader.wp(0).frame == Frame.GLOBAL  # row 0 is home


def test_px4_waypoints_get_a_home_row_that_loading_drops():
    b = _bundle(autopilot="px4")
    text = dump_waypoints(b)
    assert len(text.splitlines()) == len(b.mission) + 2  # header and home row
    back = load_waypoints(text, PROFILES["px4"])
    _same(b.mission, back.mission)
    assert math.isnan(b.mission[0].param4), "PX4 takes NaN yaw as 'keep the heading mode'"


def test_a_home_row_off_the_earth_is_refused_naming_the_row():
    lines = dump_waypoints(_bundle()).splitlines()
    cols = lines[1].split("\t")
    cols[8] = "95.0"  # the home row's latitude
    text = "\n".join([lines[0], "\t".join(cols), *lines[2:]]) + "\n"
    with pytest.raises(InputError) as err:
        load_waypoints(text, PROFILES["ardupilot"], "f.waypoints")
    assert err.value.key == "line 2 (home)" and "expected lat within [-90, 90]" in str(err.value)
