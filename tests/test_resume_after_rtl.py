"""Resume after a failsafe RTL mid-pass: the flown track says where the spray stopped, and the
resumed mission, flown, finishes the field as the unbroken flight does (simulated time, no sockets).

Tolerances, per breakpoint, as areas of the 5 m swath:
- the track's sampling: a point every 0.1 s, 0.5 m at 5 m/s; the tank runs dry somewhere between
  the last spraying point and the next, so the stop is known to one step (2.5 m2);
- ArduCopter reaches the resumed spray's switch-on waypoint a little early or late (the S-curve
  blend): measured 0.3 m of the pass with no pump latency (1.5 m2);
- with a pump latency the switch-on is placed at the pace the vehicle flies there (core.pace), so
  the spray lands where it stopped: measured 0.001 m2 sprayed twice at 0.3 s (before the pace
  model, the cruise-speed lead sprayed 1.3 m of the pass twice, 6.4 m2).
"""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest
import shapely

from gcs_planner import pipeline
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel, fly_mission
from gcs_planner.pipeline import Stages
from gcs_planner.spec import parse_mission
from gcs_planner.track import Track, boom_swath, spray_runs
from tests.core.test_resume import check_joins

STEP_S = 0.1
SEAM_M2 = 1.5  # 0.3 m of the 5 m swath: the switch-on waypoint reached early or late


FIELD = """
schema = 1
[mission]
origin = { lat = 45.7640, lon = 4.8357, alt = 170.0 }
[field]
polygon = [[0, 0], [20, 0], [20, 40], [0, 40]]
pass_angle_deg = 90
[vehicle]
spray_radius = 2.5
speed = 5.0
min_turn_radius = 2.5
max_lateral_accel = 12.5
safety_distance = 0.5
altitude = 3.0
[spray]
rate_l_ha = 10
"""
TANK_L = 0.3  # 0.005 L/m at 10 L/ha over 5 m: the first 40 m pass takes 0.2 L, the second runs dry


def field(latency_s: float) -> Stages:
    """Four 40 m passes, 5 m apart."""
    data = tomllib.loads(FIELD)
    data["vehicle"]["pump_latency_s"] = latency_s
    return Stages(parse_mission(data, "field.toml"))


def fly(
    stages: Stages, bundle, tank_l: float | None, battery_s: float | None = None
) -> tuple[FlightModel, np.ndarray, Track]:
    """``bundle`` flown by the simulator's flight model from home; the track in the file's frame."""
    spec = stages.spec
    v, limits = spec.vehicle, spec.vehicle.limits()
    home = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    fm = FlightModel(
        home,
        limits.speed_m_s,
        limits.max_lateral_accel_m_s2,
        spray_on_pwm=v.spray.on_pwm,
        pump_latency_s=v.pump_latency_s,
        litres_per_m=spec.application().litres(1.0),
        tank_l=tank_l,
        battery_s=battery_s,
    )
    fly_mission(fm, list(bundle.mission), 1 if bundle.profile.home_at_seq0 else 0, limit_s=2000.0, dt_s=STEP_S)
    latlon = home.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track]))
    xy = spec.frame().to_local(latlon)
    n = len(xy)
    alt = np.array([p.alt_m for p in fm.track])
    on = np.array([p.spraying for p in fm.track])
    return fm, xy, Track(np.arange(n) * STEP_S, latlon, alt, np.zeros(n), on)


@pytest.mark.parametrize(("latency_s", "twice_m2"), [(0.0, SEAM_M2), (0.3, SEAM_M2)])
def test_a_tank_run_dry_mid_pass_resumes_from_the_track_with_no_gap_and_no_double_dose(latency_s, twice_m2):
    stages = field(latency_s)
    planned = stages.plan()
    r = stages.problem.spray_radius_m
    target = stages.target
    _, xu, unbroken = fly(stages, planned.bundle, None)
    fm, xa, broken = fly(stages, planned.bundle, TANK_L)
    assert fm.rtl_reason == "tank empty"

    runs = spray_runs(xa, broken, slice(0, len(xa)), stages.spec.vehicle.altitude_m + 1.0)
    res = stages.resume(None, None, runs=runs)
    stop = res.stop
    assert stop is not None and not stop.snapped and stop.off_m < 0.05
    # on the second pass (x = 7.5 m), not the nearest of its neighbours 5 m either side
    assert stop.x_m == pytest.approx(7.5, abs=0.05) and 5.0 < stop.y_m < 35.0
    # the plan's own footprints: the flown part and the resumed mission spray what the plan does
    check_joins(stages, planned.route, res, stop.flown_m)
    assert res.mission.findings == ()

    _, xr, resumed = fly(stages, res.mission.bundle, None)
    # the broken flight is the unbroken one until the tank ran dry (one model, deterministic)
    k = int(np.flatnonzero(broken.spraying)[-1])
    assert np.allclose(xa[: k + 1], xu[: k + 1])
    before, after = unbroken.spraying.copy(), unbroken.spraying.copy()
    before[k + 1 :], after[:k] = False, False

    def swath(xy, on):
        return shapely.intersection(boom_swath(xy, on, r), target)

    whole = swath(xu, unbroken.spraying)
    flown, again = swath(xa, broken.spraying), swath(xr, resumed.spraying)
    gap = shapely.difference(whole, shapely.union(flown, again)).area
    # twice beyond what the unbroken flight sprays twice across the same point (detours' overlap)
    twice = shapely.intersection(flown, again).area - shapely.intersection(swath(xu, before), swath(xu, after)).area
    assert gap < SEAM_M2
    assert twice < twice_m2


def test_fly_with_a_small_tank_then_resume_from_its_track(tmp_path, capsys):
    """As a user: ``fly --tank-l`` runs dry mid-pass (RTL), ``resume --track`` writes the mission
    finishing the field from where the spray stopped, and ``validate`` passes it."""
    from gcs_planner.cli import main

    mission = tmp_path / "field.toml"
    mission.write_text(FIELD.replace("[vehicle]\n", "[vehicle]\npump_latency_s = 0.0\n"))
    track = tmp_path / "track.csv"
    argv = ["fly", str(mission), "--tank-l", str(TANK_L), "--track", str(track), "--speedup", "1000", "--json"]
    assert main(argv) == 1  # the flight ended early
    flown = json.loads(capsys.readouterr().out)
    assert not flown["complete"] and flown["ended_early"][0]["reason"] == "tank empty: RTL"
    out = tmp_path / "out"
    assert main(["resume", str(mission), "--track", str(track), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "stopped where its track's spray stopped (7.5," in text and "valid            ok" in text
    report = json.loads((out / "resume.json").read_text())
    assert report["stop_from"] == "track" and report["from_item"] is None and report["valid"]
    assert report["track_stop"]["off_route_m"] < 0.05 and not report["track_stop"]["at_switch_off"]
    # it restarts in the second pass, a run-in before the stop: not at the pass start, not at item 0
    assert report["run_in_m"] > 0 and 40.0 + 5.0 < report["resumes_at_work_m"] < 40.0 + 5.0 + 40.0
    assert main(["validate", str(out / "resume.plan"), "--mission", str(mission)]) == 0


def test_a_track_of_another_mission_is_a_one_line_error(tmp_path, capsys):
    from gcs_planner.cli import main

    mission = tmp_path / "field.toml"
    mission.write_text(FIELD)
    track = tmp_path / "track.csv"
    lat, lon = 45.7641, 4.83557  # about (-10, 11) m: beside the field
    rows = [f"{t:.1f},{lat + 1e-6 * t:.8f},{lon:.8f},3.0,5.0,1" for t in range(5)]
    track.write_text("time_s,lat_deg,lon_deg,alt_m,speed_m_s,spraying\n" + "\n".join(rows) + "\n")
    assert main(["resume", str(mission), "--track", str(track)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--track: the spray flown is not on this mission's route" in err[-1]


class _Stream:
    """A link replaying pymavlink messages from system (1, 1), one per 0.5 s of its own clock."""

    def __init__(self, msgs):
        self.msgs, self.t = list(msgs), 0.0

    def now(self):
        return self.t

    def recv(self, timeout_s):
        self.t += 0.5
        return self.msgs.pop(0) if self.msgs else None


def test_monitor_records_a_track_that_resume_reads(tmp_path, capsys, monkeypatch):
    """``monitor --track``'s recorder on a fake telemetry stream: spraying while the vehicle flies a
    leg the mission sprays, off from the RTL on; ``resume --track`` restarts at its last sprayed fix."""
    import io
    from types import SimpleNamespace

    from pymavlink.dialects.v20 import ardupilotmega as apm

    from gcs_planner.cli import main
    from gcs_planner.cli.monitor import TrackRecorder, job_plan, pump_on_to
    from gcs_planner.cli.progress import Tracker
    from gcs_planner.cli.progress_output import ProgressOutput, follow

    mission = tmp_path / "field.toml"
    mission.write_text(FIELD)
    stages = field(0.3)
    spec, bundle = stages.spec, stages.plan().bundle
    frame = spec.frame()
    items = bundle.mission
    pumps = pump_on_to(items, spec.vehicle.spray.on_pwm)
    xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg) if it.has_position else (0.0, 0.0) for it in items]))
    # the waypoint ending the second pass (x = 7.5 m, flown south): flying to it, the pump is on
    k = next(k for k in range(len(items)) if items[k].has_position and abs(xy[k, 0] - 7.5) < 0.05 and xy[k, 1] < 5)
    assert pumps[k] and not pumps[1]
    mav = apm.MAVLink(None, 1, 1)

    def pos(x, y, alt):
        ((lat, lon),) = frame.to_geo(np.array([[x, y]]))
        return mav.global_position_int_encode(0, round(lat * 1e7), round(lon * 1e7), 0, round(alt * 1000), 500, 0, 0, 0)

    armed = mav.heartbeat_encode(2, 3, 128 | 1, 3, 4)
    msgs = [armed, mav.mission_current_encode(k, len(items), 0, 0)]
    msgs += [pos(7.5, y, 3.0) for y in (35.0, 30.0, 25.0, 21.3)]
    msgs += [mav.statustext_encode(4, b"tank empty: RTL"), pos(7.5, 21.3, 8.0), pos(4.0, 10.0, 15.0)]
    msgs += [mav.heartbeat_encode(2, 3, 1, 6, 4)]  # landed, disarmed
    for m in msgs:
        m.pack(mav)  # sets the header: from (1, 1)
    tracker = Tracker(job_plan(spec, [bundle], False))
    rec = TrackRecorder(_Stream(msgs), (1, 1), tracker, [pumps])
    follow(rec, SimpleNamespace(target=(1, 1)), tracker, ProgressOutput.auto(io.StringIO(), True), 60.0)
    track = tmp_path / "track.csv"
    rec.write(str(track))
    assert [r[5] for r in rec.rows] == [True, True, True, True, False, False]
    measured, real = [], pipeline.coverage_of  # resume writes a mission: it measures no coverage
    monkeypatch.setattr(pipeline, "coverage_of", lambda *a, **k: measured.append(a) or real(*a, **k))
    assert main(["resume", str(mission), "--track", str(track), "--json"]) == 0
    assert measured == []
    report = json.loads(capsys.readouterr().out)
    stop = report["track_stop"]
    assert (stop["x_m"], stop["y_m"]) == pytest.approx((7.5, 21.3), abs=0.01) and stop["off_route_m"] < 0.01


def _write_track(path, flights):
    """A track CSV of several flights (each one's home-frame ``FlightModel`` track and frame)."""
    rows = ["time_s,lat_deg,lon_deg,alt_m,speed_m_s,spraying"]
    t0 = 0.0
    for fm, home in flights:
        ll = home.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track]))
        rows += [
            f"{t0 + p.t_s:.2f},{a:.8f},{b:.8f},{p.alt_m:.2f},{p.speed_m_s:.2f},{int(p.spraying)}"
            for p, (a, b) in zip(fm.track, ll)
        ]
        t0 += fm.t + 60.0
    path.write_text("\n".join(rows) + "\n")


def test_a_split_job_resumes_the_sortie_named_from_a_track_of_every_sortie(tmp_path, capsys):
    """The job split by a 0.4 L tank; the vehicle's tank holds 0.3 L, so each sortie runs dry: the
    track of both flights (as ``fly --track`` writes it) resumes sortie K from the K-th flight."""
    from gcs_planner.cli import main

    mission = tmp_path / "job.toml"
    mission.write_text(FIELD.replace("[vehicle]\n", "[vehicle]\ntank_l = 0.4\n"))
    stages = Stages(parse_mission(tomllib.loads(mission.read_text()), str(mission)))
    job = stages.sorties(stages.plan().route)
    flights = []
    for m in stages.sortie_missions(job):
        fm, _, _ = fly(stages, m.bundle, TANK_L)
        assert fm.rtl_reason == "tank empty"
        flights.append((fm, LocalFrame(m.bundle.home_lat_deg, m.bundle.home_lon_deg, m.bundle.home_alt_m)))
    track = tmp_path / "track.csv"
    _write_track(track, flights)
    for k in range(1, len(job.sorties) + 1):
        assert main(["resume", str(mission), "--track", str(track), "--sortie", str(k), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        # 0.3 L of the sortie's spray flown (60 m at 0.005 L/m): it resumes about 60 m into its work,
        # less what the pump sprayed early on the slow lead leg (speed x latency, 1.5 m) when the
        # sortie starts inside a pass, and one track step
        start = job.sorties[k - 1].work_m[0]
        assert report["sortie"] == k and report["sprayed_before_m"] == pytest.approx(60.0, abs=1.5 + 0.5)
        assert report["resumes_at_work_m"] > start + 60.0 and report["valid"]
    assert main(["resume", str(mission), "--track", str(track)]) == 2  # which sortie?
    assert "--sortie: missing" in capsys.readouterr().err


def test_an_item_at_the_start_of_a_spraying_leg_warns_of_the_leg_sprayed_again(tmp_path, capsys):
    from gcs_planner.cli import main

    mission = tmp_path / "field.toml"
    mission.write_text(FIELD)
    stages = field(0.3)
    items = stages.plan().bundle.mission
    xy = stages.spec.frame().to_local(np.array([(it.lat_deg, it.lon_deg) for it in items]))

    def at(x, y):
        return next(k for k in range(len(items)) if items[k].has_position and np.hypot(*(xy[k] - (x, y))) < 0.05)

    def pump_off_on_pass(x):  # the waypoint inside the pass where the pump is commanded off
        inside = [
            k
            for k in range(len(items))
            if items[k].has_position and abs(xy[k][0] - x) < 0.05 and 0.05 < xy[k][1] < 39.95
        ]
        return min(inside, key=lambda k: xy[k][1])

    # the second pass: its start (7.5, 40), the pump-off waypoint the pump's lead before its end
    # (placed at the pace the vehicle flies there), its end
    start, off, end = at(7.5, 40.0), pump_off_on_pass(7.5), at(7.5, 0.0)
    assert main(["resume", str(mission), "--from-item", str(start), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    leg = float(np.hypot(*(xy[off] - xy[start])))
    assert report["unsure_m"] == pytest.approx(leg, abs=0.01) and leg > 30.0
    assert main(["resume", str(mission), "--from-item", str(start)]) == 0
    assert f"may have gone on up to {leg:.1f} m past item {start}" in capsys.readouterr().out
    assert main(["resume", str(mission), "--from-item", str(end), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["unsure_m"] < 0.01  # the turn after the pass is dry


@pytest.mark.parametrize("latency_s", [0.0, 0.3])
def test_a_battery_empty_in_the_turn_resumes_at_the_next_pass_start(latency_s):
    """The spray went off at the first pass's end (early by the pump lead flown slowly, with a
    latency), the battery ran out in the turn after it: the first pass is done, nothing sprayed
    again; the resumed mission starts at the second pass with no run-in."""
    stages = field(latency_s)
    planned = stages.plan()
    _, _, unbroken = fly(stages, planned.bundle, None)
    off = int(np.flatnonzero(unbroken.spraying[:-1] & ~unbroken.spraying[1:])[0])
    fm, xy, track = fly(stages, planned.bundle, None, battery_s=float(unbroken.t_s[off]) + 1.5)
    assert fm.rtl_reason == "battery empty"
    res = stages.resume(None, None, runs=spray_runs(xy, track, slice(0, len(xy)), 4.0))
    assert res.stop is not None and res.stop.snapped and res.sprayed_m == pytest.approx(40.0)  # the whole first pass
    pass2 = next(r for r in res.resumed.sortie.route.segments if r.spraying)
    assert pass2.segment.start == pytest.approx((7.5, 40.0), abs=1e-6)
    assert res.resumed.entry_m == res.resumed.at_m


def test_online_resume_with_a_track_uploads_the_mission_from_its_stop(tmp_path, capsys):
    """``resume --port CONN --track FILE``: the vehicle (fake clock) says which mission it holds, the
    track where the spray stopped; the resumed mission is uploaded and verified."""
    from gcs_planner.cli import _parser
    from gcs_planner.cli.resume_cmd import resume_on_vehicle, track_runs
    from tests.cli.test_resume_cli import _holding, _vehicle_that_stopped_at

    mission = tmp_path / "field.toml"
    mission.write_text(FIELD)
    stages = Stages(parse_mission(tomllib.loads(FIELD), str(mission)))
    bundle = stages.plan().bundle
    fm, _, _ = fly(stages, bundle, TANK_L)
    track = tmp_path / "track.csv"
    _write_track(track, [(fm, LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m))])
    lb, core, vehicle = _vehicle_that_stopped_at(None)  # landed: it says nothing of its progress
    _holding(lb, vehicle, bundle)
    args = _parser().parse_args(["resume", str(mission), "--port", "loopback", "--track", str(track), "--json"])
    assert resume_on_vehicle(args, stages, lb, vehicle) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["stop_from"] == "track" and report["verified"] and report["sortie"] is None
    expected = stages.resume(None, None, runs=track_runs(str(track), stages, None)).mission.bundle.mission
    assert [(i.command, i.x, i.y) for i in core.server.stored[0][1:]] == [(i.command, i.x, i.y) for i in expected[1:]]
