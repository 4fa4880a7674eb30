"""gcs-plan resume as a user runs it: offline from an item number, and on a vehicle that says where
it stopped (fake clock), and once over a real UDP socket to the built-in simulator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gcs_planner import pipeline
from gcs_planner.cli import _parser, main
from gcs_planner.cli.resume_cmd import resume_on_vehicle
from gcs_planner.core.segments import Line
from gcs_planner.errors import LinkError, VehicleStateError
from gcs_planner.formats.qgc_plan import load_plan
from gcs_planner.mavlink.messages import Count, ItemReached, MissionCurrent, Position
from gcs_planner.mavlink.protocol import Timing
from gcs_planner.mavlink.session import find_vehicle
from gcs_planner.mavlink.sim.loopback import Loopback, Scripted
from gcs_planner.mavlink.sim.mission_server import MissionServer
from gcs_planner.mavlink.sim.runner import SimConfig, SimVehicle, free_udp_port
from gcs_planner.mavlink.sim.vehicle import VehicleCore
from gcs_planner.mavlink.upload import upload_bundle
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission
from tests.conftest import split_pond_text
from tests.core.test_resume import leg_item


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    """``split_pond_text()`` as a file."""
    path = tmp_path_factory.mktemp("resume") / "job.toml"
    path.write_text(split_pond_text())
    return path


@pytest.fixture(scope="module")
def stages(job):
    """The job's stages, planned once for the module (each test reads them, none changes them)."""
    return Stages(load_mission(str(job)))


def mid_item(stages: Stages, sortie: int) -> int:
    """An item in the middle of sortie ``sortie``'s spraying: a waypoint where the spray is on."""
    m = stages.sortie(sortie)
    frame = stages.spec.frame()
    segs = m.sortie.route.segments
    ends = np.array([r.segment.end for r in segs if r.spraying][2:-2])
    items = m.bundle.mission
    xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg) for it in items]))
    for k, it in enumerate(items):
        if it.has_position and np.min(np.hypot(*(ends - xy[k]).T)) < 0.05:
            return k
    raise AssertionError("no waypoint inside the spraying")


def test_offline_resume_writes_a_valid_mission(job, stages, tmp_path, capsys):
    n = mid_item(stages, 2)
    out = tmp_path / "out"
    assert main(["resume", str(job), "--from-item", str(n), "--sortie", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"sortie 2 stopped at item {n}" in text and "valid            ok" in text
    assert sorted(p.name for p in out.iterdir()) == ["resume.json", "resume.plan", "resume.waypoints"]
    report = json.loads((out / "resume.json").read_text())
    assert report["valid"] and report["from_item"] == n and report["sortie"] == 2
    bundle = load_plan((out / "resume.plan").read_text(), "resume.plan")
    assert len(bundle.mission) == report["mission_items"]
    assert main(["validate", str(out / "resume.plan"), "--mission", str(job)]) == 0


def test_resume_needs_an_item_or_a_port(job, capsys):
    assert main(["resume", str(job)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--from-item: missing" in err[0]


def _vehicle_that_stopped_at(current: int | None):
    """A simulated ArduPilot, and beside it (as the same system) what the autopilot says of its
    progress: MISSION_CURRENT streamed at 1 Hz (``_reached_from_now``: MISSION_ITEM_REACHED once each)."""
    from gcs_planner.mission.items import Cmd, Frame, item
    from gcs_planner.mission.profiles import PROFILES

    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=457640000, y=48357000, z=170.0)
    core = VehicleCore(MissionServer(PROFILES["ardupilot"], home, {0: 650, 1: 70, 2: 10}))
    reporter = Scripted((1, 1), [], heartbeat=None if current is None else MissionCurrent(current))
    lb = Loopback([core], [reporter])
    vehicle = find_vehicle(lb, 5.0)
    return lb, core, vehicle


def _reached_from_now(lb, reached: int) -> None:
    lb.others[0].script = [(lb.t + 0.2 + 0.05 * k, ItemReached(k), None) for k in range(1, reached + 1)]


def _holding(lb, vehicle, bundle):
    upload_bundle(lb, vehicle, bundle, timing=Timing(0.5, 5))
    lb.sent.clear()


def test_online_resume_finds_the_sortie_flown_and_where_it_stopped_and_uploads(job, stages, capsys):
    n = mid_item(stages, 2)
    lb, core, vehicle = _vehicle_that_stopped_at(n + 1)  # flying to n + 1: n is the last one reached
    _holding(lb, vehicle, stages.sortie(2).bundle)
    args = _parser().parse_args(["resume", str(job), "--port", "loopback", "--json"])  # which sortie: asked
    assert resume_on_vehicle(args, stages, lb, vehicle) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["from_item"] == n and report["sortie"] == 2 and report["verified"]
    expected = stages.resume(n, 2).mission.bundle.mission
    held = core.server.stored[0]
    assert len(held) == len(expected)
    assert [(i.command, i.x, i.y) for i in held[1:]] == [(i.command, i.x, i.y) for i in expected[1:]]


def test_online_resume_prefers_the_latest_item_reached(job, stages, capsys, monkeypatch):
    n = mid_item(stages, 2)
    lb, _, vehicle = _vehicle_that_stopped_at(None)
    _holding(lb, vehicle, stages.sortie(2).bundle)
    _reached_from_now(lb, n)
    args = _parser().parse_args(["resume", str(job), "--sortie", "2", "--port", "loopback", "--json"])
    measured, real = [], pipeline.coverage_of  # resume writes a mission: it measures no coverage
    monkeypatch.setattr(pipeline, "coverage_of", lambda *a, **k: measured.append(a) or real(*a, **k))
    assert resume_on_vehicle(args, Stages(load_mission(str(job))), lb, vehicle) == 0  # stages of its own
    assert json.loads(capsys.readouterr().out)["from_item"] == n
    assert measured == []


def test_a_vehicle_holding_another_mission_is_refused(job, stages):
    lb, _, vehicle = _vehicle_that_stopped_at(30)
    _holding(lb, vehicle, stages.resume(mid_item(stages, 2), 2).mission.bundle)  # a resumed one, say
    args = _parser().parse_args(["resume", str(job), "--port", "loopback"])
    with pytest.raises(VehicleStateError, match=r"not .*job.toml's any of its sorties: its item numbers say nothing"):
        resume_on_vehicle(args, stages, lb, vehicle)
    assert not any(isinstance(rx.msg, Count) for rx in lb.sent), "nothing uploaded"


def test_a_vehicle_that_says_nothing_is_a_one_line_error(job, stages):
    lb, _, vehicle = _vehicle_that_stopped_at(None)
    _holding(lb, vehicle, stages.sortie(2).bundle)
    args = _parser().parse_args(["resume", str(job), "--sortie", "2", "--port", "loopback"])
    with pytest.raises(LinkError, match="give --from-item N"):
        resume_on_vehicle(args, stages, lb, vehicle)


def test_resume_upload_over_udp_to_the_simulator(job, stages, capsys):
    n = mid_item(stages, 1)
    port = free_udp_port()
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", SimConfig(boot_s=0.0, home=(45.7640, 4.8357, 170.0))).start()
    try:
        argv = ["resume", str(job), "--sortie", "1", "--from-item", str(n), "--port", f"udpout:127.0.0.1:{port}"]
        assert main(argv) == 0
        out = capsys.readouterr().out
        assert "uploaded         mission" in out
        assert len(sim.server.stored[0]) == len(stages.resume(n, 1).mission.bundle.mission)
    finally:
        sim.stop()


def _hovering_at(lb, lat_lon, alt_m):
    lb.others[0].script += [(lb.t + 0.1 * k, Position(*lat_lon, alt_m), None) for k in range(300)]


@pytest.mark.parametrize(("alt_m", "by_position"), [(3.0, True), (0.0, False)])
def test_online_resume_uses_where_the_vehicle_hovers_not_where_it_landed(job, stages, capsys, alt_m, by_position):
    """Flying to item n + 1, halfway along a straight spraying leg: hovering there (3 m up) is
    the stop; on the ground (landed, say, under the leg) the last item reached says only that the
    spray stopped somewhere on that leg: refused, asking for the track (or --from-item to accept
    spraying the leg again)."""
    m = stages.sortie(2)
    frame = stages.spec.frame()
    items = m.bundle.mission
    xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg) for it in items]))
    n, leg = next(
        (leg_item(items, xy, r.segment), r)
        for r in m.sortie.route.segments
        if r.spraying and isinstance(r.segment, Line) and r.segment.length_m > 4 and leg_item(items, xy, r.segment)
    )
    mid = frame.to_geo(np.array([np.add(leg.segment.start, leg.segment.end) / 2]))[0]
    lb, _, vehicle = _vehicle_that_stopped_at(n + 1)
    _holding(lb, vehicle, m.bundle)
    _hovering_at(lb, (float(mid[0]), float(mid[1])), alt_m)
    args = _parser().parse_args(["resume", str(job), "--sortie", "2", "--port", "loopback", "--json"])
    if not by_position:
        with pytest.raises(VehicleStateError, match=rf"item {n} says only .* give --track FILE.csv"):
            resume_on_vehicle(args, stages, lb, vehicle)
        assert not any(isinstance(rx.msg, Count) for rx in lb.sent), "nothing uploaded"
        return
    assert resume_on_vehicle(args, stages, lb, vehicle) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["stop_from"] == "position" and report["verified"]
