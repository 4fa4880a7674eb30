"""Our uploader against MAVSDK's MissionRawServer, an independent autopilot-side implementation."""

import pytest

from gcs_planner.mavlink.link import Link
from gcs_planner.mavlink.protocol import Timing, Upload
from gcs_planner.mavlink.upload import run_transfer
from gcs_planner.mission.items import Cmd, item
from tests.mavlink.test_sim_link import paper_bundle
from tests.mavsdk_peer import mavsdk_mission_server, wait_for
from tests.udp_relay import LossyRelay


def _fields(i):
    return (i.seq, i.frame, i.command, i.autocontinue, i.x, i.y, i.mission_type)


def _upload(port, items, timing):
    with Link(f"udpout:127.0.0.1:{port}") as link:
        v = link.find_vehicle(5.0)
        up = Upload(items, 0, timing)
        run_transfer(link, up, (v.system, v.component))
    return up


def test_paper_mission_arrives_item_for_item():
    items = list(paper_bundle("px4").mission)
    with mavsdk_mission_server() as (port, incoming):
        up = _upload(port, items, Timing(0.5, 5))
        assert up.done and up.error is None
        assert wait_for(lambda: incoming)
    _, got = incoming[-1]
    assert [_fields(g) for g in got] == [_fields(i) for i in items]
    for g, i in zip(got, items):
        for a, b in ((g.param1, i.param1), (g.param2, i.param2), (g.z, i.z)):
            assert a == pytest.approx(b, rel=1e-6)


def test_1000_items_through_a_link_that_drops_5_percent_each_way():
    # one seeded run: MAVSDK's server waits about half a second before asking again, so this takes a minute
    seed = 0
    items = [item(k, Cmd.NAV_WAYPOINT, x=473977420 + 10 * k, y=85455940 + 7 * k, z=3.0) for k in range(1000)]
    with mavsdk_mission_server() as (port, incoming), LossyRelay(port, 0.05, seed) as relay:
        up = _upload(relay.port, items, Timing(0.3, 30))
        assert up.done and up.error is None
        assert wait_for(lambda: incoming)
        assert relay.dropped > 50, "the relay did drop datagrams"
    _, got = incoming[-1]
    assert [_fields(g) for g in got] == [_fields(i) for i in items]
