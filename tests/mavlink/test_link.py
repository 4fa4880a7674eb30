"""The pymavlink edge: per-sender parsing, message conversion, and the MAVLink numbers against the dialect."""

import subprocess
import sys

import pytest
from pymavlink.dialects.v20 import ardupilotmega as dialect

from gcs_planner.mavlink.link import DatagramParsers, to_received
from gcs_planner.mavlink.messages import Capability, Heartbeat, ItemInt, MissionResult
from gcs_planner.mission.items import Cmd, Frame, MissionType, has_location


def _packed(msg, mavlink1=False, system=1, component=1):
    mav = dialect.MAVLink(None, system, component)
    return msg.pack(mav, force_mavlink1=mavlink1)


def test_a_partial_frame_from_one_sender_does_not_swallow_anothers_message():
    parsers = DatagramParsers()
    hb = _packed(dialect.MAVLink_heartbeat_message(2, 3, 0, 0, 0, 3))
    assert parsers.parse(bytes([0xFD, 0x30, 0, 0, 7]), ("127.0.0.1", 1111)) == []
    got = parsers.parse(hb, ("127.0.0.1", 2222))
    assert [m.get_type() for m in got] == ["HEARTBEAT"]


def test_one_parser_for_all_senders_would_have_lost_it():
    # the defect the per-sender parsers fix, shown with pymavlink's single parser
    p = dialect.MAVLink(None, 255, 190)
    p.robust_parsing = True
    p.parse_buffer(bytes([0xFD, 0x30, 0, 0, 7]))
    got = p.parse_buffer(_packed(dialect.MAVLink_heartbeat_message(2, 3, 0, 0, 0, 3))) or []
    assert "HEARTBEAT" not in [m.get_type() for m in got]


def test_float_mission_item_becomes_an_item_in_dege7():
    raw = dialect.MAVLink_mission_item_message(255, 190, 4, 3, 16, 0, 1, 0, 0, 0, 0, 47.397742, 8.545594, 3.0, 0)
    m = dialect.MAVLink(None, 1, 1).parse_buffer(_packed(raw))[0]
    rx = to_received(m)
    assert isinstance(rx.msg, ItemInt) and rx.msg.as_float
    assert abs(rx.msg.item.x - 473977420) < 40 and rx.target == (255, 190) and rx.src == (1, 1)


def test_mavlink1_frames_are_recognised():
    m = dialect.MAVLink(None, 1, 1).parse_buffer(_packed(dialect.MAVLink_heartbeat_message(2, 3, 0, 0, 0, 3), True))[0]
    rx = to_received(m)
    assert rx.mavlink1 and isinstance(rx.msg, Heartbeat) and rx.target is None


@pytest.mark.parametrize(
    ("enum", "prefix", "name"),
    [
        (Cmd, "MAV_CMD_", "MAV_CMD"),
        (Frame, "MAV_FRAME_", "MAV_FRAME"),
        (MissionResult, "MAV_MISSION_", "MAV_MISSION_RESULT"),
        (Capability, "MAV_PROTOCOL_CAPABILITY_", "MAV_PROTOCOL_CAPABILITY"),
    ],
)
def test_our_mavlink_numbers_are_the_dialects(enum, prefix, name):
    values = {e.name: n for n, e in dialect.enums[name].items()}
    for member in enum:
        assert values[prefix + member.name] == member.value, member


def test_mission_types_are_the_dialects():
    values = {e.name: n for n, e in dialect.enums["MAV_MISSION_TYPE"].items()}
    for name in ("MISSION", "FENCE", "RALLY"):
        assert values["MAV_MISSION_TYPE_" + name] == getattr(MissionType, name)


def test_has_location_comes_from_the_dialect():
    assert has_location(Cmd.NAV_WAYPOINT) and has_location(Cmd.NAV_RALLY_POINT)
    assert not has_location(Cmd.DO_CHANGE_SPEED) and not has_location(Cmd.NAV_RETURN_TO_LAUNCH)


def test_the_cli_imports_no_pymavlink():
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import gcs_planner.cli"], capture_output=True, text=True, check=True
    )
    assert "pymavlink" not in out.stderr
