"""Real UDP on 127.0.0.1 against the project's simulated autopilot."""

import contextlib
import socket
import time
from dataclasses import replace

import pytest

from gcs_planner.errors import LinkError, LinkTimeout, MissionRejected, VerifyMismatch
from gcs_planner.mavlink.link import Link, signing_key
from gcs_planner.mavlink.protocol import Timing
from gcs_planner.mavlink.readback import compare_items
from gcs_planner.mavlink.sim.runner import Faults, SimConfig, SimVehicle, free_udp_port
from gcs_planner.mavlink.upload import download_bundle, download_items, upload_bundle, upload_verified
from gcs_planner.mission.items import Cmd, Frame, item
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

FAST = Timing(0.1, 20)


@contextlib.contextmanager
def sim_and_link(config=None, faults=None, key=None):
    config = config or SimConfig(boot_s=0.0, timeout_s=0.05)
    faults = faults or Faults()
    port = free_udp_port()
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", config, faults).start()
    try:
        with Link(f"udpout:127.0.0.1:{port}", key=key) as link:
            v = link.find_vehicle(5.0, system=config.system_id)
            yield sim, link, v, v
    finally:
        sim.stop()


def paper_bundle(autopilot="ardupilot"):
    from gcs_planner.mission.convert import SprayOutput

    spec = load_mission(MISSIONS / "paper_sec4.toml")
    if autopilot == "px4":
        spec = replace(
            spec,
            mission=replace(spec.mission, autopilot="px4"),
            vehicle=replace(spec.vehicle, spray=SprayOutput("actuator", 1)),
        )
    bundle = plan_mission(spec).bundle
    assert bundle is not None
    return bundle


def synthetic(n):
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=473977420, y=85455940, z=488.0)
    return [home] + [item(k, Cmd.NAV_WAYPOINT, x=473977420 + 10 * k, y=85455940 + 7 * k, z=3.0) for k in range(1, n)]


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_paper_mission_download_equals_upload(autopilot):
    bundle = paper_bundle(autopilot)
    with sim_and_link(SimConfig(autopilot=autopilot, boot_s=0.0, timeout_s=0.05)) as (sim, link, target, v):
        assert v.autopilot == bundle.profile.autopilot_id
        reports = upload_bundle(link, target, bundle, timing=FAST)
        assert all(r.verified and r.attempts == 1 for r in reports)
        back, _ = download_bundle(link, target, bundle.profile, timing=FAST)
    for sent, got, t in (
        (bundle.mission, back.mission, 0),
        (bundle.fence, back.fence, 1),
        (bundle.rally, back.rally, 2),
    ):
        assert compare_items(list(sent), list(got), bundle.profile, t) == []
    if autopilot == "ardupilot":  # the documented read-back changes, and nothing else
        assert all(g.frame == Frame.GLOBAL for s, g in zip(bundle.mission, back.mission) if s.frame == Frame.MISSION)


def test_300_items_with_20_percent_loss_duplicates_and_reordering():
    # one real-UDP run; the seeded sweeps run on the fake clock (test_link_scenarios.py)
    items = synthetic(300)
    faults = Faults(loss=0.2, duplicate=0.05, reorder=0.05, seed=0)
    config = SimConfig(boot_s=0.0, timeout_s=0.002, retries=200, mission_capacity=2000)
    with sim_and_link(config, faults) as (sim, link, target, _):
        report = upload_verified(link, target, items, 0, PROFILES["ardupilot"], timing=Timing(0.005, 200))
    assert report.verified


def test_capacity_exceeded_is_no_space_and_keeps_the_previous_mission():
    with sim_and_link(SimConfig(boot_s=0.0, timeout_s=0.05, mission_capacity=50)) as (sim, link, target, _):
        first = synthetic(20)
        assert upload_verified(link, target, first, 0, PROFILES["ardupilot"], timing=FAST).verified
        with pytest.raises(MissionRejected) as info:
            upload_verified(link, target, synthetic(80), 0, PROFILES["ardupilot"], timing=FAST)
        assert info.value.capacity == 50 and "takes 50 mission items" in str(info.value)
        still, _ = download_items(link, target, 0, FAST)
    assert compare_items(first, still, PROFILES["ardupilot"], 0) == []


def test_ardupilot_refuses_uploads_just_after_boot_and_the_uploader_waits():
    with sim_and_link(SimConfig(boot_s=0.6, timeout_s=0.05)) as (sim, link, target, _):
        report = upload_verified(link, target, synthetic(10), 0, PROFILES["ardupilot"], timing=FAST)
    assert report.verified and any("starting" in n for n in report.notes)


def test_signing_rejects_unsigned_and_wrong_keys_and_accepts_the_right_one():
    key = signing_key("correct horse battery staple")
    port = free_udp_port()
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", SimConfig(boot_s=0.0, timeout_s=0.05, signing_key=key)).start()
    try:
        for wrong in (None, signing_key("another passphrase")):
            # unsigned: the vehicle ignores us (upload times out); wrong key: we cannot even read it
            with pytest.raises(LinkError), Link(f"udpout:127.0.0.1:{port}", key=wrong) as link:
                v = link.find_vehicle(2.0, system=1)
                upload_verified(
                    link,
                    v,
                    synthetic(5),
                    0,
                    PROFILES["ardupilot"],
                    timing=Timing(0.05, 3),
                    attempts=1,
                )
            assert sim.server.stored[0] == [sim.server.home], "nothing got through"
        with Link(f"udpout:127.0.0.1:{port}", key=key) as link:
            v = link.find_vehicle(5.0, system=1)
            assert upload_verified(link, v, synthetic(5), 0, PROFILES["ardupilot"], timing=FAST).verified
        assert len(sim.server.stored[0]) == 5
    finally:
        sim.stop()


def test_reboot_mid_upload_is_a_clear_error_and_a_second_upload_succeeds():
    items = synthetic(60)
    config = SimConfig(boot_s=0.3, timeout_s=0.05)
    with sim_and_link(config, Faults(reboot_after_items=20)) as (sim, link, target, _):
        with pytest.raises((LinkTimeout, VerifyMismatch)) as info:
            upload_verified(link, target, items, 0, PROFILES["ardupilot"], timing=Timing(0.1, 3), attempts=1)
        assert "no answer" in str(info.value) or "not verified" in str(info.value)
        time.sleep(1.5)  # the vehicle is back
        assert upload_verified(link, target, items, 0, PROFILES["ardupilot"], timing=FAST).verified


def test_junk_from_another_sender_does_not_corrupt_the_vehicles_messages():
    # we listen (udpin); the vehicle and a noisy neighbour both send to us. The neighbour's datagrams are
    # the start of a MAVLink 2 frame: with one parser for all senders they would swallow the vehicle's next
    port = free_udp_port()
    with Link(f"udpin:127.0.0.1:{port}") as link:
        sim = SimVehicle(f"udpout:127.0.0.1:{port}", SimConfig(boot_s=0.0, timeout_s=0.05)).start()
        junk = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            stop = time.monotonic() + 30
            v = None
            while v is None and time.monotonic() < stop:
                junk.sendto(bytes([0xFD, 0x30, 0, 0, 7]), ("127.0.0.1", port))
                try:
                    v = link.find_vehicle(0.5, system=1)
                except LinkError:
                    pass
            assert v is not None

            def noisy(*_a):
                junk.sendto(bytes([0xFD, 0x30, 0, 0, 7]), ("127.0.0.1", port))

            report = upload_verified(link, v, synthetic(150), 0, PROFILES["ardupilot"], timing=FAST, progress=noisy)
            assert report.verified and report.attempts == 1 and not report.notes
        finally:
            junk.close()
            sim.stop()
