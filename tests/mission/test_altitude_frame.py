"""[mission] altitude_frame: terrain-relative nav items for ArduPilot, QGC's terrain mode, refused for PX4."""

from __future__ import annotations

import json
import random
from dataclasses import replace

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import common

from gcs_planner.cli import main
from gcs_planner.formats.qgc_plan import dump_plan, load_plan
from gcs_planner.formats.waypoints import dump_waypoints, load_waypoints
from gcs_planner.mavlink.protocol import Download, Timing, Upload
from gcs_planner.mavlink.readback import compare_items
from gcs_planner.mavlink.sim.mission_server import MissionServer
from gcs_planner.mission.convert import route_to_mission
from gcs_planner.mission.items import Cmd, Frame
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.mission.validate import validate_bundle
from gcs_planner.pipeline import checks_for, plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS
from tests.mavlink.test_protocol import _join

NAV = (Cmd.NAV_TAKEOFF, Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT, Cmd.NAV_LAND)


def _spec(frame="terrain", **mission):
    spec = load_mission(MISSIONS / "paper_sec4.toml")
    return replace(spec, mission=replace(spec.mission, altitude_frame=frame, **mission))


@pytest.fixture(scope="module")
def terrain():
    spec = _spec(end="land")
    return spec, plan_mission(spec).bundle


def test_frame_numbers_are_the_dialects():
    for f in (Frame.GLOBAL_TERRAIN_ALT, Frame.GLOBAL_TERRAIN_ALT_INT):
        assert common.enums["MAV_FRAME"][int(f)].name == f"MAV_FRAME_{f.name}"
    assert (int(Frame.GLOBAL_TERRAIN_ALT), int(Frame.GLOBAL_TERRAIN_ALT_INT)) == (10, 11)


def test_terrain_puts_every_nav_item_in_the_terrain_frame(terrain):
    spec, b = terrain
    relative = plan_mission(_spec("relative", end="land")).bundle
    assert b.mission[0].frame == Frame.GLOBAL  # ArduPilot's home stays AMSL
    nav = [it for it in b.mission[1:] if it.command in NAV]
    assert nav and {it.frame for it in nav} == {Frame.GLOBAL_TERRAIN_ALT}
    assert {it.frame for it in relative.mission[1:] if it.command in NAV} == {Frame.GLOBAL_RELATIVE_ALT}
    # the same items otherwise: only the frame says what the altitude is measured from
    assert [replace(it, frame=0) for it in b.mission] == [replace(it, frame=0) for it in relative.mission]
    assert validate_bundle(b, checks_for(spec)) == []


def test_validator_accepts_both_terrain_spellings_and_refuses_them_for_px4(terrain):
    spec, b = terrain
    as_int = replace(b, mission=tuple(replace(it, frame=11) if it.frame == 10 else it for it in b.mission))
    assert validate_bundle(as_int, checks_for(spec)) == []
    px4 = replace(b, profile=PROFILES["px4"], mission=b.mission[1:])
    found = [f for f in validate_bundle(px4, checks_for(spec)) if f.check == "unsupported-frame"]
    assert len(found) == sum(it.command in NAV for it in b.mission[1:]) and "terrain frame 10" in found[0].message
    with pytest.raises(ValueError, match="px4"):
        route_to_mission(plan_mission(spec).route, spec.frame(), PROFILES["px4"], spec.mission_settings())


def test_plan_file_uses_qgc_terrain_frame_mode_and_round_trips(terrain):
    _, b = terrain
    text = dump_plan(b)
    doc = json.loads(text)
    assert doc["mission"]["globalPlanAltitudeMode"] == 4  # QGC's AltitudeModeTerrainFrame
    located = [it for it in doc["mission"]["items"] if it["command"] in NAV]
    assert {(it["AltitudeMode"], it["frame"]) for it in located} == {(4, 10)}
    back = load_plan(text)
    assert all(x.same_as(y) for x, y in zip(b.mission, back.mission)) and len(back.mission) == len(b.mission)
    relative = json.loads(dump_plan(plan_mission(_spec("relative")).bundle))["mission"]
    assert relative["globalPlanAltitudeMode"] == 1 and {i["AltitudeMode"] for i in relative["items"]} == {1}


def test_waypoints_frame_column_is_10_and_pymavlink_reads_it(terrain, tmp_path):
    _, b = terrain
    path = tmp_path / "m.waypoints"
    path.write_text(dump_waypoints(b))
    rows = [line.split("\t") for line in path.read_text().splitlines()[1:]]
    assert rows[0][2] == "0" and {r[2] for r in rows[1:] if int(r[3]) in NAV} == {"10"}
    back = load_waypoints(path.read_text(), b.profile)
    assert [it.frame for it in back.mission] == [it.frame for it in b.mission]
    wp = mavwp.MAVWPLoader()
    wp.load(str(path))
    assert [wp.wp(k).frame for k in range(wp.count())] == [it.frame for it in b.mission]


@pytest.mark.parametrize("sent_frame", [Frame.GLOBAL_TERRAIN_ALT, Frame.GLOBAL_TERRAIN_ALT_INT])
def test_ardupilot_read_back_of_either_spelling_verifies(terrain, sent_frame):
    _, b = terrain
    mission = [replace(it, frame=int(sent_frame)) if it.frame == 10 else it for it in b.mission]
    server = MissionServer(PROFILES["ardupilot"], b.mission[0], {0: 1000, 1: 70, 2: 10}, timeout_s=0.05)
    _join(Upload(mission, 0, Timing(0.1, 20)), server, random.Random(1), drop=0.0)
    down = Download(0, Timing(0.1, 20))
    _join(down, server, random.Random(2), drop=0.0)
    assert {it.frame for it in down.items[1:] if it.command in NAV} == {Frame.GLOBAL_TERRAIN_ALT}  # 10 back
    assert compare_items(mission, down.items, b.profile, 0) == []


def test_px4_with_terrain_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "m.toml"
    text = (MISSIONS / "paper_sec4.toml").read_text()
    text = text.replace("[mission]", '[mission]\nautopilot = "px4"\naltitude_frame = "terrain"', 1)
    text = text.replace("[vehicle]", "[vehicle]\nspray_output = { actuator = 1 }", 1)
    path.write_text(text)
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: [mission] altitude_frame: PX4 refuses terrain frames" in err[0]
    assert not (tmp_path / "out").exists()
