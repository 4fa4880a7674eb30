"""The mission-transfer state machines as named scenarios on a fake clock (after MAVSDK's transfer tests)."""

import random

import pytest

from gcs_planner.errors import LinkTimeout, MissionRejected
from gcs_planner.mavlink.messages import Ack, ClearAll, Count, ItemInt, Request, RequestList
from gcs_planner.mavlink.messages import MissionResult as Result
from gcs_planner.mavlink.protocol import Clear, Download, Timing, Upload
from gcs_planner.mavlink.sim.mission_server import MissionServer
from gcs_planner.mission.items import Cmd, Frame, item
from gcs_planner.mission.profiles import PROFILES

T = Timing(timeout_s=1.0, retries=3)


def items(n, mission_type=0):
    return [
        item(k, Cmd.NAV_WAYPOINT, x=470000000 + k, y=80000000 + k, z=3.0, mission_type=mission_type) for k in range(n)
    ]


def test_upload_sends_count_first():
    up = Upload(items(3), 0, T)
    assert up.start(0.0) == [Count(3, 0)]


def test_upload_resends_count_after_timeout():
    up = Upload(items(3), 0, T)
    up.start(0.0)
    assert up.tick(0.5) == []
    assert up.tick(1.01) == [Count(3, 0)]


def test_upload_answers_each_request_with_its_item():
    its = items(3)
    up = Upload(its, 0, T)
    up.start(0.0)
    for k in range(3):
        assert up.receive(Request(k, 0), 0.1) == [ItemInt(its[k])]
    assert up.receive(Ack(Result.ACCEPTED, 0, opaque_id=77), 0.2) == []
    assert up.done and up.error is None and up.opaque_id == 77


def test_upload_resends_item_after_repeated_request():
    its = items(3)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    assert up.receive(Request(0, 0), 0.2) == [ItemInt(its[0])]


def test_upload_answers_requests_out_of_order():
    its = items(4)
    up = Upload(its, 0, T)
    up.start(0.0)
    assert up.receive(Request(2, 0), 0.1) == [ItemInt(its[2])]
    assert up.receive(Request(0, 0), 0.1) == [ItemInt(its[0])]


def test_upload_waits_for_the_vehicle_to_ask_again_mid_transfer():
    its = items(3)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(1, 0), 0.1)
    assert up.tick(1.2) == [], "an unrequested item would be taken as the next one by some vehicles"
    assert up.receive(Request(1, 0), 1.3) == [ItemInt(its[1])]


def test_upload_resends_the_final_item_when_its_ack_is_late():
    its = items(2)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    up.receive(Request(1, 0), 0.2)
    assert up.tick(1.3) == [ItemInt(its[1])]


def test_upload_ack_arrives_too_early():
    up = Upload(items(3), 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    up.receive(Ack(Result.ACCEPTED, 0), 0.2)
    assert up.done and isinstance(up.error, MissionRejected) and "1 of 3" in str(up.error)


@pytest.mark.parametrize("code", [1, 2, 3, 5, 6, 7, 8, 9, 10, 11, 12, 14, 15])
def test_upload_nack_of_each_kind_is_a_specific_error(code):
    up = Upload(items(2), 0, T)
    up.start(0.0)
    if code != Result.DENIED:  # (a DENIED once the vehicle asks for our items: the test below)
        up.receive(Request(0, 0), 0.05)
    up.receive(Ack(code, 0), 0.1)
    assert isinstance(up.error, MissionRejected) and up.error.ack_code == code
    assert f"MISSION_ACK {code}" in str(up.error) and "rejected" in str(up.error)
    # busy, cancelled or a generic error end this attempt only; a refusal of the items is final
    assert up.retriable == (code in (1, 14, 15))
    if not up.retriable:
        assert "item 0 (MAV_CMD_NAV_WAYPOINT (16))" in str(up.error)


@pytest.mark.parametrize("result", [Result.INVALID_SEQUENCE, Result.DENIED])
def test_upload_mid_transfer_answers_that_are_not_the_end(result):
    """ArduPilot answers a duplicated item INVALID_SEQUENCE, and a late read-back request of ours
    DENIED, while it takes our items: it carries on asking, and so does the upload."""
    its = items(3)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    up.receive(Ack(result, 0), 0.15)
    assert not up.done
    assert up.receive(Request(1, 0), 0.2) == [ItemInt(its[1])]
    up.receive(Request(2, 0), 0.25)
    if result == Result.DENIED:  # after the final item: only the read-back can tell
        up.receive(Ack(result, 0), 0.3)
        assert up.done and up.retriable and up.uncertain


def test_upload_error_after_the_resent_final_item_is_uncertain_not_a_refusal():
    # ArduPilot: the transfer is over (its ACCEPTED was lost), a resent final item gets MISSION_ACK ERROR
    its = items(2)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    up.receive(Request(1, 0), 0.2)
    assert up.tick(1.3) == [ItemInt(its[1])]
    up.receive(Ack(Result.ERROR, 0), 1.4)
    assert up.done and up.uncertain and up.retriable


def test_unsupported_answer_to_the_count_names_the_mission_type_not_a_command():
    up = Upload(items(2, mission_type=1), 1, T)
    up.start(0.0)
    up.receive(Ack(Result.UNSUPPORTED, 1), 0.1)
    assert "does not support fence transfers" in str(up.error) and "command" not in str(up.error)
    dl = Download(2, T)
    dl.start(0.0)
    dl.receive(Ack(Result.UNSUPPORTED, 2), 0.1)
    assert "does not support rally transfers" in str(dl.error)


def test_download_takes_float_mission_item_replies():
    its = items(2)
    dl = Download(0, T, legacy=True)
    dl.start(0.0)
    assert dl.receive(Count(2, 0), 0.1) == [Request(0, 0, legacy=True)]
    assert dl.receive(ItemInt(its[0], as_float=True), 0.2) == [Request(1, 0, legacy=True)]
    dl.receive(ItemInt(its[1], as_float=True), 0.3)
    assert dl.done and dl.as_float and dl.items == its


def test_upload_no_space_says_how_many_items_fit():
    up = Upload(items(700), 0, T)
    up.start(0.0)
    up.capacity_hint = 650  # from the vehicle's STATUSTEXT "Only 650 items are supported"
    up.receive(Ack(Result.NO_SPACE, 0), 0.1)
    assert isinstance(up.error, MissionRejected) and up.error.capacity == 650
    assert "takes 650 mission items" in str(up.error)


def test_upload_ignores_random_unrelated_messages():
    rng = random.Random(4)
    its = items(2)
    up = Upload(its, 0, T)
    up.start(0.0)
    junk = [
        Request(rng.randint(-5, 50), 1),
        Ack(Result.ACCEPTED, 2),
        Count(9, 0),
        RequestList(0),
        ClearAll(0),
        Request(99, 0),
        ItemInt(its[0]),
    ]
    for _ in range(200):
        assert up.receive(rng.choice(junk), 0.1) in ([], [ItemInt(its[0])])
    assert not up.done


def test_upload_gives_up_after_the_retries():
    up = Upload(items(2), 0, T)
    up.start(0.0)
    sent = [up.tick(1.01 + 1.01 * k) for k in range(3)]
    assert all(s == [Count(2, 0)] for s in sent)
    assert up.tick(10.0) == [] and isinstance(up.error, LinkTimeout)


def test_upload_knows_when_only_the_final_ack_was_lost():
    its = items(2)
    up = Upload(its, 0, T)
    up.start(0.0)
    up.receive(Request(0, 0), 0.1)
    up.receive(Request(1, 0), 0.2)
    for k in range(5):
        up.tick(1.3 + k * 1.1)
    assert isinstance(up.error, LinkTimeout) and up.final_ack_lost


def test_upload_cancel_tells_the_vehicle():
    up = Upload(items(2), 0, T)
    up.start(0.0)
    assert up.cancel(0.1) == [Ack(Result.OPERATION_CANCELLED, 0)]
    assert up.done and up.cancel(0.2) == []


def test_download_requests_list_then_each_item_then_acks():
    its = items(3, mission_type=1)
    dl = Download(1, T)
    assert dl.start(0.0) == [RequestList(1)]
    assert dl.receive(Count(3, 1, opaque_id=5), 0.1) == [Request(0, 1)]
    assert dl.receive(ItemInt(its[0]), 0.2) == [Request(1, 1)]
    assert dl.receive(ItemInt(its[0]), 0.2) == []  # a duplicate
    assert dl.receive(ItemInt(its[2]), 0.2) == []  # out of sequence: the request for 1 stands
    assert dl.receive(ItemInt(its[1]), 0.3) == [Request(2, 1)]
    assert dl.receive(ItemInt(its[2]), 0.4) == [Ack(Result.ACCEPTED, 1)]
    assert dl.done and dl.items == its and dl.opaque_id == 5


def test_download_resends_request_list_and_item_requests():
    dl = Download(0, T)
    dl.start(0.0)
    assert dl.tick(1.1) == [RequestList(0)]
    dl.receive(Count(2, 0), 1.2)
    assert dl.tick(2.3) == [Request(0, 0)]


def test_download_of_an_empty_list():
    dl = Download(2, T)
    dl.start(0.0)
    assert dl.receive(Count(0, 2), 0.1) == [Ack(Result.ACCEPTED, 2)]
    assert dl.done and dl.items == []


def test_clear_until_acked():
    cl = Clear(0, T)
    assert cl.start(0.0) == [ClearAll(0)]
    assert cl.tick(1.1) == [ClearAll(0)]
    cl.receive(Ack(Result.ACCEPTED, 0), 1.2)
    assert cl.done and cl.error is None


def _join(up, server, rng, drop, now=0.0, limit=20000):
    """Two real state machines over a fake lossy link; returns the time it took."""
    to_server = list(up.start(now))
    to_client = []
    steps = 0
    while not up.done and steps < limit:
        steps += 1
        now += 0.01
        for m in to_server:
            if rng.random() >= drop:
                to_client += server.receive(m, now)
        to_server = []
        for m in to_client:
            if rng.random() >= drop:
                to_server += up.receive(m, now)
        to_client = server.tick(now)
        to_server += up.tick(now)
    return now


@pytest.mark.parametrize("profile", ["ardupilot", "px4"])
@pytest.mark.parametrize("seed", range(5))
def test_two_state_machines_over_a_lossy_fake_link(profile, seed):
    p = PROFILES[profile]
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=1, y=2, z=3.0)
    server = MissionServer(p, home, {0: 1000, 1: 70, 2: 10}, timeout_s=0.05, retries=50)
    its = items(200)
    up = Upload(its, 0, Timing(0.1, 50))
    _join(up, server, random.Random(seed), drop=0.2)
    # done, or (ArduPilot, its ACCEPTED lost, the resent final item answered ERROR) uncertain: then
    # the read-back decides, and what the server holds is what it would find
    assert up.done and (up.error is None or (p.home_at_seq0 and up.uncertain))
    stored = server.stored[0]
    assert len(stored) == 200
    start = 1 if p.home_at_seq0 else 0  # ArduPilot keeps its own home as item 0
    assert [s.x for s in stored[start:]] == [i.x for i in its[start:]]
    if p.home_at_seq0:
        assert stored[0].x == home.x


def test_server_refuses_more_than_its_capacity_and_keeps_the_old_mission():
    p = PROFILES["px4"]
    server = MissionServer(p, item(0, 16), {0: 5, 1: 0, 2: 0})
    server.stored[0] = items(3)
    assert server.receive(Count(6, 0), 0.0) == [Ack(Result.NO_SPACE, 0)]
    assert server.statustext == ["Only 5 items are supported"]
    assert len(server.stored[0]) == 3
