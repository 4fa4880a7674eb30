"""The link in the real world, case by case (issue 13), on the fake clock: our session against
simulated vehicles with ArduPilot's and PX4's habits, other ground stations, companion computers
and peripherals on one shared medium. Each scenario runs in milliseconds."""

from dataclasses import replace

import pytest

from gcs_planner.errors import LinkError, MissionRejected, VehicleStateError, VerifyMismatch
from gcs_planner.formats.waypoints import dump_waypoints, load_waypoints
from gcs_planner.mavlink.messages import (
    Ack,
    Autopilot,
    Capability,
    Count,
    Heartbeat,
    ItemInt,
    MavType,
    MissionResult,
    Request,
    RequestList,
)
from gcs_planner.mavlink.protocol import Download, Timing
from gcs_planner.mavlink.session import find_vehicle, run_transfer
from gcs_planner.mavlink.sim.loopback import Loopback, Scripted
from gcs_planner.mavlink.sim.mission_server import HABITS, MissionServer
from gcs_planner.mavlink.sim.vehicle import VehicleCore
from gcs_planner.mavlink.upload import clear_types, download_bundle, upload_bundle, upload_verified
from gcs_planner.mission.bundle import MissionBundle
from gcs_planner.mission.items import Cmd, Frame, MissionType, item
from gcs_planner.mission.profiles import PROFILES

T = Timing(0.5, 5)
HOME = (473977420, 85455940)
NO_FENCE_CAPS = Capability.MISSION_INT | Capability.MISSION_FLOAT


def mission(n, autopilot="ardupilot", start_x=HOME[0]):
    out = []
    if PROFILES[autopilot].home_at_seq0:
        out.append(item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=HOME[0], y=HOME[1], z=488.0))
    while len(out) < n:
        k = len(out)
        out.append(item(k, Cmd.NAV_WAYPOINT, x=start_x + 10 * k, y=HOME[1] + 7 * k, z=3.0))
    return out


def fence(n=4):
    return [
        item(
            k,
            Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            frame=Frame.GLOBAL,
            params=(n, 0, 0, 0),
            x=HOME[0] + (k % 2) * 1000,
            y=HOME[1] + (k // 2) * 1000,
            mission_type=MissionType.FENCE,
        )
        for k in range(n)
    ]


def rally(n=2):
    return [
        item(k, Cmd.NAV_RALLY_POINT, x=HOME[0] + 100 * k, y=HOME[1], z=10.0, mission_type=MissionType.RALLY)
        for k in range(n)
    ]


def bundle(autopilot="ardupilot", n=20, fence_items=(), rally_items=()):
    return MissionBundle(
        PROFILES[autopilot],
        HOME[0] / 1e7,
        HOME[1] / 1e7,
        488.0,
        5.0,
        tuple(mission(n, autopilot)),
        tuple(fence_items),
        tuple(rally_items),
    )


def vehicle(
    autopilot="ardupilot",
    system=1,
    component=1,
    *,
    habits=None,
    mavlink1=None,
    capacity=1000,
    autopilot_id=None,
    timeout_s=1.0,
):
    p = PROFILES[autopilot]
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=HOME[0], y=HOME[1], z=488.0)
    # ArduPilot asks again after 1 s and cancels after 8 s of silence
    server = MissionServer(p, home, {0: capacity, 1: 70, 2: 10}, habits=habits, timeout_s=timeout_s, retries=7)
    return VehicleCore(server, system, component, mavlink1=mavlink1, autopilot=autopilot_id)


def connect(*vehicles, others=(), **kw):
    lb = Loopback(list(vehicles), list(others), **kw)
    return lb, find_vehicle(lb, 5.0)


def sent_types(lb):
    return {rx.msg.mission_type for rx in lb.sent if isinstance(rx.msg, Count)}


# -- 1. only the mission types the file holds are touched -----------------------------------------
def test_waypoints_upload_leaves_the_vehicles_fence_and_rally_alone():
    v = vehicle()
    v.server.stored[1], v.server.stored[2] = fence(), rally()
    lb, found = connect(v)
    reports = upload_bundle(lb, found, bundle(), timing=T)
    assert [r.mission_type for r in reports] == ["mission"] and reports[0].verified
    assert sent_types(lb) == {0}, "no MISSION_COUNT 0 for fence or rally"
    assert v.server.stored[1] == fence() and v.server.stored[2] == rally()


def test_clearing_the_fence_takes_an_explicit_clear_fence():
    v = vehicle()
    v.server.stored[1], v.server.stored[2] = fence(), rally()
    lb, found = connect(v)
    reports = upload_bundle(lb, found, bundle(), timing=T, clear_fence=True)
    assert [r.mission_type for r in reports] == ["mission", "fence"]
    assert v.server.stored[1] == [] and v.server.stored[2] == rally()


# -- 2. several vehicles on one link --------------------------------------------------------------
def test_two_autopilots_answering_are_refused_and_listed():
    lb = Loopback([vehicle(system=1), vehicle("px4", system=2)])
    with pytest.raises(VehicleStateError) as info:
        find_vehicle(lb, 5.0)
    text = str(info.value)
    assert "system 1 (ArduPilot)" in text and "system 2 (PX4)" in text and "--target-system" in text


def test_target_system_chooses_one_and_the_other_is_left_alone():
    a, b = vehicle(system=1), vehicle(system=2)
    lb = Loopback([a, b])
    found = find_vehicle(lb, 5.0, system=2)
    assert found.system == 2
    assert upload_bundle(lb, found, bundle(), timing=T)[0].verified
    assert len(b.server.stored[0]) == 20 and a.server.stored[0] == [a.server.home]


# -- 3. messages meant for someone else -----------------------------------------------------------
def test_denied_meant_for_another_ground_station_does_not_end_our_upload():
    # a second GCS (system 254) keeps asking for the mission: ArduPilot answers it DENIED while we upload
    other = Scripted((254, 190), [(0.02 * k, RequestList(0), (1, 1)) for k in range(1, 200)])
    v = vehicle()
    lb, found = connect(v, others=[other])
    report = upload_verified(lb, found, mission(200), 0, PROFILES["ardupilot"], timing=T)
    assert report.verified and report.attempts == 1
    denied = [rx for rx in other.heard if isinstance(rx.msg, Ack) and rx.msg.result == MissionResult.DENIED]
    assert denied and all(rx.target == (254, 190) for rx in denied), "the DENIED went to the other GCS"


def test_our_own_late_read_back_request_answered_denied_does_not_end_our_upload():
    """A read-back request of ours from an attempt before, queued on a slow link, reaches ArduPilot
    while it takes our next upload: it answers us DENIED, but the transfer it is taking is ours (it
    asked us for items), so the upload goes on (under load the simulator's real-socket test saw
    three attempts lost this way)."""
    late = Scripted((255, 190), [(0.02 * k, RequestList(0), (1, 1)) for k in range(1, 200)])
    lb, found = connect(vehicle(), others=[late])
    report = upload_verified(lb, found, mission(200), 0, PROFILES["ardupilot"], timing=T)
    assert report.verified and report.attempts == 1
    denied = [rx for rx in late.heard if isinstance(rx.msg, Ack) and rx.msg.result == MissionResult.DENIED]
    assert denied and all(rx.target == (255, 190) for rx in denied), "ArduPilot answered us DENIED"


def test_companion_computer_downloading_mid_upload_is_not_an_answer_to_us():
    companion = Scripted((1, 191), [(0.05 * k, RequestList(0), (1, 1)) for k in range(1, 80)])
    lb, found = connect(vehicle(), others=[companion])
    assert upload_verified(lb, found, mission(100), 0, PROFILES["ardupilot"], timing=T).verified


def test_an_ack_from_another_component_or_for_another_target_is_ignored():
    # the companion (same system, component 191) keeps saying ACCEPTED and INVALID_SEQUENCE to us
    acks = [Ack(MissionResult.ACCEPTED, 0), Ack(MissionResult.ERROR, 0)]
    noise = Scripted((1, 191), [(0.01 * k, acks[k % 2], (255, 190)) for k in range(2000)])
    lb, found = connect(vehicle(), others=[noise])
    assert upload_verified(lb, found, mission(50), 0, PROFILES["ardupilot"], timing=T).attempts == 1


# -- 4. ArduPilot's and PX4's answers to lost and duplicated messages ------------------------------
def _drop_first(kind, result=None, party_is_us=True):
    dropped = []

    def tamper(rx, party):
        if dropped or not isinstance(rx.msg, kind) or (result is not None and rx.msg.result != result):
            return None
        if party_is_us != (not isinstance(party, VehicleCore | Scripted)):
            return None
        dropped.append(rx)
        return 0

    return tamper, dropped


def test_ardupilot_lost_final_ack_then_error_to_the_resent_item_is_decided_by_read_back():
    lb, found = connect(vehicle())
    lb.tamper, dropped = _drop_first(Ack, MissionResult.ACCEPTED)
    report = upload_verified(lb, found, mission(30), 0, PROFILES["ardupilot"], timing=T)
    assert dropped and report.verified and report.attempts == 1
    assert any("MISSION_ACK 1" in n and "every item arrived" in n for n in report.notes)


def test_ardupilot_duplicated_request_gets_invalid_sequence_and_the_upload_goes_on():
    doubled = []

    def tamper(rx, party):
        if isinstance(rx.msg, Request) and rx.msg.seq == 5 and not doubled and not isinstance(party, VehicleCore):
            doubled.append(rx)
            return 2
        return None

    v = vehicle()
    lb, found = connect(v)
    lb.tamper = tamper
    report = upload_verified(lb, found, mission(30), 0, PROFILES["ardupilot"], timing=T)
    assert doubled and report.verified and report.attempts == 1


def outage_from_now(lb, after_s, length_s):
    lb.outages = [(lb.t + after_s, lb.t + after_s + length_s)]


@pytest.mark.parametrize("down_s", [7.8, 9.0])
def test_ardupilot_link_down_for_seconds_recovers_within_the_attempts(down_s):
    # 7.8 s: ArduPilot still waits (it cancels after 8 s); 9 s: it has cancelled. Either way a clean retry.
    lb, found = connect(vehicle())
    outage_from_now(lb, 0.3, down_s)
    report = upload_verified(lb, found, mission(300), 0, PROFILES["ardupilot"], timing=Timing(1.5, 5), attempts=3)
    assert report.verified and report.attempts <= 3


def _old_and_new(v):
    v.server.stored[0] = mission(500, start_x=HOME[0] + 5)
    return mission(500)


def test_a_failed_attempt_says_the_vehicle_holds_part_new_part_old():
    v = vehicle()
    lb, found = connect(v)
    new = _old_and_new(v)
    outage_from_now(lb, 0.3, 9.0)
    with pytest.raises(VerifyMismatch) as info:
        upload_verified(lb, found, new, 0, PROFILES["ardupilot"], timing=Timing(1.5, 5), attempts=1)
    text = str(info.value)
    assert "holds 500 mission items: the first" in text and "from this upload, then" in text, text


def test_the_next_attempt_starts_clean_with_a_cancel_then_a_new_count():
    v = vehicle()
    lb, found = connect(v)
    new = _old_and_new(v)
    outage_from_now(lb, 0.3, 9.0)
    report = upload_verified(lb, found, new, 0, PROFILES["ardupilot"], timing=Timing(1.5, 5), attempts=2)
    assert report.verified and report.attempts == 2
    seq = [rx.msg for rx in lb.sent if isinstance(rx.msg, Ack | Count)]
    counts = [k for k, m in enumerate(seq) if isinstance(m, Count)]
    second = next(k for k in counts if k > 0 and not isinstance(seq[k - 1], Count))
    assert seq[second - 1] == Ack(MissionResult.OPERATION_CANCELLED, 0)


def test_ardupilot_refusal_mid_upload_says_the_vehicle_holds_part_new_part_old():
    # ArduPilot writes items as they arrive: a refusal at item 30 leaves 30 new items and the old rest
    habits = replace(HABITS["ardupilot"], refused_commands=frozenset({Cmd.DO_SET_RELAY}))
    v = vehicle(habits=habits)
    v.server.stored[0] = mission(50, start_x=HOME[0] + 5)
    lb, found = connect(v)
    new = mission(60)
    new[30] = item(30, Cmd.DO_SET_RELAY, frame=Frame.MISSION, params=(0, 1, 0, 0))
    with pytest.raises(MissionRejected) as info:
        upload_verified(lb, found, new, 0, PROFILES["ardupilot"], timing=T)
    text = str(info.value)
    assert "item 30 (MAV_CMD_DO_SET_RELAY (181))" in text and "MISSION_ACK 3" in text
    assert "holds 50 mission items: the first 30 from this upload, then 20 that are not" in text


def test_px4_answers_a_resent_final_item_with_accepted_again():
    lb, found = connect(vehicle("px4"))
    lb.tamper, dropped = _drop_first(Ack, MissionResult.ACCEPTED)
    report = upload_verified(lb, found, mission(30, "px4"), 0, PROFILES["px4"], timing=T)
    assert dropped and report.verified and report.attempts == 1 and not report.notes


def test_px4_still_busy_with_a_stalled_upload_is_cancelled_before_the_next_attempt():
    v = vehicle("px4", timeout_s=0.25)  # PX4 asks again every 250 ms and gives up after 2 s here
    lb, found = connect(v)
    outage_from_now(lb, 0.1, 1.3)
    report = upload_verified(lb, found, mission(100, "px4"), 0, PROFILES["px4"], timing=Timing(0.3, 2), attempts=3)
    assert report.verified and report.attempts == 2
    assert any(isinstance(rx.msg, Ack) and rx.msg.result == MissionResult.OPERATION_CANCELLED for rx in lb.sent)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_1000_items_through_20_percent_loss_and_5_percent_duplicates(autopilot, seed):
    # the vehicle asks again every 250 ms (PX4's retry); we wait 10 x 0.5 s before giving up
    lb, found = connect(vehicle(autopilot, timeout_s=0.25), loss=0.2, duplicate=0.05, seed=seed)
    report = upload_verified(lb, found, mission(1000, autopilot), 0, PROFILES[autopilot], timing=Timing(0.5, 10))
    assert report.verified


# -- 5. PX4's frames and its actuator output -------------------------------------------------------
def test_px4_reads_frames_back_as_their_int_twins_and_the_upload_verifies():
    v = vehicle("px4")
    lb, found = connect(v)
    assert upload_bundle(lb, found, bundle("px4", 10, fence(), rally()), timing=T)[0].verified
    got, _ = Download(0, T), None
    run_transfer(lb, got, found)
    assert {i.frame for i in got.items} == {Frame.GLOBAL_RELATIVE_ALT_INT}, "PX4 in INT mode: 3 reads back as 6"


def test_px4_refuses_do_set_servo_naming_the_item_and_takes_do_set_actuator():
    servo = mission(10, "px4")
    servo[4] = item(4, Cmd.DO_SET_SERVO, frame=Frame.MISSION, params=(9, 1900, 0, 0))
    lb, found = connect(vehicle("px4"))
    with pytest.raises(MissionRejected) as info:
        upload_verified(lb, found, servo, 0, PROFILES["px4"], timing=T)
    assert "item 4 (MAV_CMD_DO_SET_SERVO (183))" in str(info.value)
    assert "holds no mission items" in str(info.value), "PX4 commits only a complete upload"
    actuator = list(servo)
    actuator[4] = item(4, Cmd.DO_SET_ACTUATOR, frame=Frame.MISSION, params=(1, 0, 0, 0))
    assert upload_verified(lb, found, actuator, 0, PROFILES["px4"], timing=T).verified


# -- 6./7. vehicles without fence or rally, MAVLink 1 ports, firmware that ignores mission_type ----
def fenceless(**kw):
    h = replace(HABITS["ardupilot"], types=frozenset({0}), capabilities=NO_FENCE_CAPS, **kw)
    return vehicle(habits=h)


def test_a_vehicle_without_fence_takes_a_mission_only_file_and_download_and_clear_work():
    v = fenceless()
    lb, found = connect(v)
    assert upload_bundle(lb, found, bundle(), timing=T)[0].verified
    got, notes = download_bundle(lb, found, PROFILES["ardupilot"], timing=T)
    assert len(got.mission) == 20 and any("fence not read" in n for n in notes)
    cleared, notes = clear_types(lb, found, [0, 1, 2], T)
    assert cleared == ["mission"] and len(notes) == 2


def test_a_file_with_a_fence_is_refused_whole_by_a_vehicle_without_fence():
    v = fenceless()
    lb, found = connect(v)
    with pytest.raises(VehicleStateError) as info:
        upload_bundle(lb, found, bundle(fence_items=fence()), timing=T)
    assert "MISSION_FENCE" in str(info.value) and sent_types(lb) == set(), "nothing sent"


def test_old_firmware_that_ignores_mission_type_keeps_its_mission():
    # ArduPilot 3.x: a fence COUNT would land in the mission. Its AUTOPILOT_VERSION has no MISSION_FENCE.
    v = vehicle(habits=replace(HABITS["ardupilot"], ignores_mission_type=True, capabilities=NO_FENCE_CAPS))
    lb, found = connect(v)
    assert upload_bundle(lb, found, bundle(), timing=T)[0].verified
    with pytest.raises(VehicleStateError):
        upload_bundle(lb, found, bundle(fence_items=fence()), timing=T)
    assert len(v.server.stored[0]) == 20, "the verified mission is still there"


def test_refused_mission_type_reads_as_unsupported_type():
    lb, found = connect(fenceless())
    with pytest.raises(MissionRejected) as info:
        run_transfer(lb, Download(1, T), found)
    assert "does not support fence transfers (MISSION_ACK 3)" in str(info.value)


@pytest.mark.parametrize("mode", ["port", "only"])
def test_mavlink1_vehicle_gets_its_mission_in_mavlink1_and_no_fence(mode):
    v = vehicle(mavlink1=mode)
    lb, found = connect(v)
    assert found.mavlink1
    assert upload_bundle(lb, found, bundle(), timing=T)[0].verified
    assert all(rx.mavlink1 for rx in lb.sent if not isinstance(rx.msg, Heartbeat))
    with pytest.raises(VehicleStateError) as info:
        upload_bundle(lb, found, bundle(fence_items=fence()), timing=T)
    assert "MAVLink 1" in str(info.value) and "SERIALn_PROTOCOL" in str(info.value)


# -- 8. who is the vehicle ------------------------------------------------------------------------
def test_companion_and_gimbal_heartbeats_are_not_taken_for_the_vehicle():
    others = [
        Scripted((1, 191), [], Heartbeat(MavType.ONBOARD_CONTROLLER, Autopilot.GENERIC)),
        Scripted((1, 154), [], Heartbeat(MavType.GIMBAL, Autopilot.GENERIC)),
        Scripted((254, 190), [], Heartbeat(MavType.GCS, Autopilot.INVALID)),
    ]
    lb = Loopback([vehicle()], others)
    found = find_vehicle(lb, 5.0)
    assert (found.system, found.component, found.autopilot) == (1, 1, Autopilot.ARDUPILOTMEGA)


def test_only_a_companion_on_the_link_is_reported_as_such():
    lb = Loopback([], [Scripted((1, 191), [], Heartbeat(MavType.ONBOARD_CONTROLLER, Autopilot.GENERIC))])
    with pytest.raises(LinkError) as info:
        find_vehicle(lb, 3.0)
    assert "heard only system 1 component 191 (ONBOARD_CONTROLLER)" in str(info.value)


def test_a_generic_autopilot_takes_a_generic_profile_upload():
    v = vehicle("generic", autopilot_id=Autopilot.GENERIC)
    lb, found = connect(v)
    assert found.autopilot == Autopilot.GENERIC
    assert upload_bundle(lb, found, bundle("generic", 50), timing=T)[0].verified


# -- 9. the smaller ones --------------------------------------------------------------------------
def test_float_mission_item_replies_are_read_and_compared_at_float_precision():
    v = vehicle(habits=replace(HABITS["ardupilot"], capabilities=Capability.MISSION_FLOAT | Capability.MISSION_FENCE))
    lb, found = connect(v)
    assert upload_bundle(lb, found, bundle(), timing=T)[0].verified
    assert any(isinstance(rx.msg, Request) and rx.msg.legacy for rx in lb.sent)
    assert any(isinstance(rx.msg, ItemInt) and rx.msg.as_float for rx in lb.sent)


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_an_empty_downloaded_mission_writes_waypoints_that_load_back(autopilot):
    v = vehicle(autopilot)
    v.server.stored[0] = []
    lb, found = connect(v)
    got, _ = download_bundle(lb, found, PROFILES[autopilot], timing=T)
    assert got.mission == ()
    back = load_waypoints(dump_waypoints(got), PROFILES[autopilot])
    assert len(back.mission) == (1 if autopilot == "ardupilot" else 0)
