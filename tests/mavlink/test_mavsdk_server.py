"""Our uploader against MAVSDK's MissionRawServer, an independent autopilot-side implementation."""

import json
import subprocess

import pytest

from gcs_planner.mavlink.link import Link
from gcs_planner.mavlink.protocol import Timing, Upload
from gcs_planner.mavlink.session import run_transfer
from tests.conftest import ROOT
from tests.mavlink.test_sim_link import paper_bundle
from tests.mavsdk_peer import mavsdk_mission_server, upload_command, wait_for, write_waypoints
from tests.udp_relay import LossyRelay


def _fields(i):
    return (i.seq, i.frame, i.command, i.autocontinue, i.x, i.y, i.mission_type)


def test_paper_mission_arrives_item_for_item():
    items = list(paper_bundle("px4").mission)
    with mavsdk_mission_server() as (port, incoming):
        with Link(f"udpout:127.0.0.1:{port}") as link:
            v = link.find_vehicle(5.0, system=1)
            up = Upload(items, 0, Timing(0.5, 5))
            run_transfer(link, up, v)
        assert up.done and up.error is None
        assert wait_for(lambda: incoming)
    _, got = incoming[-1]
    assert [_fields(g) for g in got] == [_fields(i) for i in items]
    for g, i in zip(got, items):
        for a, b in ((g.param1, i.param1), (g.param2, i.param2), (g.z, i.z)):
            assert a == pytest.approx(b, rel=1e-6, nan_ok=True)  # PX4 pump items leave other actuators NaN


def test_cli_upload_of_a_waypoints_file_with_autopilot_generic_through_a_lossy_relay(tmp_path):
    # the user's command against MAVSDK's server (MAV_AUTOPILOT_GENERIC), 5 % of datagrams dropped each
    # way, verified by read-back; bench/upload.py --runs 20 measures the 1,000-item success rates
    n = 60
    wp = tmp_path / "m.waypoints"
    write_waypoints(wp, n)
    with mavsdk_mission_server() as (port, incoming), LossyRelay(port, 0.05, 3) as relay:
        cmd = upload_command(wp, relay.port, timeout_s=0.2, retries=20)
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=ROOT)
        assert r.returncode == 0, r.stdout + r.stderr[-2000:]
        out = json.loads(r.stdout.strip().splitlines()[-1])
        assert out["verified"] and out["untouched"] == ["fence", "rally"]
        assert wait_for(lambda: incoming) and len(incoming[-1][1]) == n
        assert relay.dropped > 0
