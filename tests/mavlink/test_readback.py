"""The documented read-back changes: what ArduPilot and PX4 give back for what they were sent."""

import math

import pytest

from gcs_planner.mavlink.readback import ardupilot_stored, compare_items
from gcs_planner.mission.items import Cmd, item
from gcs_planner.mission.profiles import PROFILES

AP = PROFILES["ardupilot"]


def land(param1=0.0, param4=0.0):
    return item(1, Cmd.NAV_LAND, params=(param1, 0.0, 0.0, param4), x=473977420, y=85455940, z=0.0)


@pytest.mark.parametrize(("sent", "back"), [(0.0, 1.0), (math.nan, 1.0), (90.0, 1.0), (-3.0, -1.0)])
def test_arducopter_reads_nav_land_yaw_back_as_its_direction_flag(sent, back):
    # AP_Mission::mission_cmd_to_mavlink_int: packet.param4 = loiter_ccw ? -1 : 1
    assert ardupilot_stored(land(param4=sent)).param4 == back


def test_a_landing_ardupilot_echoes_as_it_stores_it_verifies_and_a_changed_altitude_does_not():
    home = item(0, Cmd.NAV_WAYPOINT, x=473977420, y=85455940, z=488.0)
    sent = [home, land()]
    vehicle = [home, item(1, Cmd.NAV_LAND, params=(0.0, 0.0, 0.0, 1.0), x=473977420, y=85455940, z=0.0)]
    assert compare_items(sent, vehicle, AP, 0) == []
    wrong = [home, item(1, Cmd.NAV_LAND, params=(5.0, 0.0, 0.0, 1.0), x=473977420, y=85455940, z=0.0)]
    assert compare_items(sent, wrong, AP, 0) == ["item 1: param1 sent 0.0, vehicle has 5.0"]


def test_the_read_back_change_is_ardupilots_only():
    sent = [item(0, Cmd.NAV_WAYPOINT, x=1, y=1, z=1.0), land()]
    assert compare_items(sent, [sent[0], land(param4=1.0)], PROFILES["generic"], 0) != []
