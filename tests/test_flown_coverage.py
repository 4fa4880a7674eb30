"""Flown coverage: the boom's swath from a track, seams between sorties, and the simulator's tank,
battery and failsafe RTL, on a small split field flown offline (no sockets, simulated time)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from gcs_planner.core.coverage import footprint
from gcs_planner.core.segments import Arc, Line
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel, fly_mission
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission
from gcs_planner.track import boom_swath, job_seams, planned_swaths, seam_cover

ROOT = Path(__file__).resolve().parents[1]


def test_the_boom_swath_of_a_circle_has_no_wedge_gaps():
    # a half circle of radius 10 m sampled every 0.5 degrees: the boom sweeps the annulus R +- r_p
    a = np.radians(np.arange(0.0, 180.01, 0.5))
    xy = np.column_stack((10.0 * np.cos(a), 10.0 * np.sin(a)))
    exact = footprint(Arc((0.0, 0.0), 10.0, 0.0, math.pi), 2.0).area  # pi / 2 x (12^2 - 8^2)
    swath = boom_swath(xy, np.ones(len(xy), bool), 2.0)
    assert swath.area == pytest.approx(exact, rel=1e-3)
    # flat-ended rectangles per step would miss r_p^2 / 2 per radian turned: 2 m^2 over pi
    rects = shapely.union_all([footprint(Line(tuple(p), tuple(q)), 2.0) for p, q in zip(xy, xy[1:])])
    assert exact - rects.area == pytest.approx(2.0 * math.pi / 2.0 * 2.0 / 2.0 * 2.0, rel=0.05)


def test_hovering_while_spraying_adds_nothing_and_keeps_the_heading():
    xy = np.array([[0.0, 0.0], [0.0, 5.0], [0.0, 5.0], [0.0, 5.0], [0.0, 10.0]])
    swath = boom_swath(xy, np.ones(5, bool), 1.0)
    assert swath.area == pytest.approx(20.0, rel=1e-9)
    assert boom_swath(xy, np.array([1, 1, 0, 0, 0], bool), 1.0).area == pytest.approx(10.0)


@pytest.fixture(scope="module")
def split_job(tmp_path_factory):
    """The paper field (flight profile) with a 0.3 L tank at 10 L/ha: two sorties, the break inside a pass."""
    text = (ROOT / "missions" / "paper_sec4_flight.toml").read_text()
    path = tmp_path_factory.mktemp("job") / "job.toml"
    extra = "[vehicle]\ntank_l = 0.3\nflight_time_min = 4\n"
    path.write_text(text.replace("[vehicle]\n", extra, 1) + "\n[spray]\nrate_l_ha = 10\n")
    spec = load_mission(path)
    stages = Stages(spec)
    planned = stages.plan()
    job = stages.sorties(planned.route)
    return spec, stages, planned, job, stages.sortie_missions(job)


def fly(spec, bundle, **kw):
    """One mission flown in the simulator's flight model; the track in the mission file's frame."""
    limits, v = spec.vehicle.limits(), spec.vehicle
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    app = spec.application()
    fm = FlightModel(
        frame,
        limits.speed_m_s,
        limits.max_lateral_accel_m_s2,
        pump_latency_s=v.pump_latency_s,
        litres_per_m=app.litres(1.0),
        tank_l=kw.pop("tank_l", v.tank_l),
        battery_s=kw.pop("battery_s", 60.0 * v.flight_time_min),
        **kw,
    )
    fly_mission(fm, list(bundle.mission), 1, limit_s=2000.0, dt_s=0.02)  # 3 cm apart at the seams
    xy = spec.frame().to_local(frame.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track])))
    return fm, xy, np.array([p.spraying for p in fm.track])


@pytest.fixture(scope="module")
def flown(split_job):
    """Both sorties flown once (an unlimited tank: the plan fills it to the last drop)."""
    spec, stages, _, _, missions = split_job
    return [fly(spec, m.bundle, tank_l=None) for m in missions]


def test_every_sortie_flies_to_its_end_and_the_seam_is_neither_skipped_nor_doubled(split_job, flown):
    spec, stages, planned, job, missions = split_job
    assert len(job.sorties) == 2
    r = stages.problem.spray_radius_m
    swaths = []
    for m, (fm, xy, spraying) in zip(missions, flown):
        assert fm.landed and fm.rtl_reason is None and fm.reached[-1] == len(m.bundle.mission) - 1
        swaths.append(shapely.intersection(boom_swath(xy, spraying, r), stages.target))
    seams = job_seams(job)
    assert len(seams) == 1  # sortie 1 stops inside pass 3, where sortie 2 starts
    plan_seam = seam_cover(planned_swaths(job, r), seams, stages.target, r)[0]
    assert plan_seam.skipped_m2 < 1e-6 and plan_seam.twice_m2 < 1e-6
    flown = seam_cover(swaths, seams, stages.target, r)[0]
    # both sorties switch the pump at the same slow speed there, so their early switches line up:
    # a gap or double dose thinner than 0.25 m across the 4 m strip
    assert flown.skipped_m2 < 1.0 and flown.twice_m2 < 1.0
    assert flown.skipped_m2 + flown.twice_m2 > 0.0  # a real flight is not exact


def test_the_flown_coverage_is_within_one_percent_of_the_plan(split_job, flown):
    """Each pump switch is commanded early by what the vehicle flies in the pump's latency at its
    pace there (``core.pace``), not at cruise speed: the spray lands where the plan says."""
    spec, stages, planned, job, missions = split_job
    r = stages.problem.spray_radius_m
    swaths = [boom_swath(xy, spraying, r) for _, xy, spraying in flown]
    flown = shapely.intersection(shapely.union_all(swaths), stages.target).area / stages.target.area * 100.0
    assert flown >= planned.coverage.coverage_pct - 1.0


def test_the_pump_lead_is_what_the_coverage_loses(split_job):
    """With the pump latency 0 (switches commanded where the spray must switch, the simulator's pump
    instant) the flown coverage is within 0.5 % of the plan's: what is left is corner rounding."""
    from dataclasses import replace

    spec = split_job[0]
    spec0 = replace(spec, vehicle=replace(spec.vehicle, pump_latency_s=0.0))
    stages = Stages(spec0)
    planned = stages.plan()
    r = stages.problem.spray_radius_m
    swaths = [
        boom_swath(*fly(spec0, m.bundle, tank_l=None)[1:], r)
        for m in stages.sortie_missions(stages.sorties(planned.route))
    ]
    flown = shapely.intersection(shapely.union_all(swaths), stages.target).area / stages.target.area * 100.0
    assert planned.coverage.coverage_pct - 0.5 < flown < planned.coverage.coverage_pct


def test_the_tank_empties_at_the_planned_flow_and_the_vehicle_returns(split_job, flown):
    spec, stages, planned, job, missions = split_job
    fm = flown[0][0]
    planned_l = spec.application().litres(job.sorties[0].sprayed_m)
    assert fm.sprayed_l == pytest.approx(planned_l, rel=0.05)  # the same formula; the flown spray differs a little
    small, _, _ = fly(spec, missions[0].bundle, tank_l=0.1)
    assert small.rtl_reason == "tank empty" and small.sprayed_l == pytest.approx(0.1)
    assert "tank empty: RTL" in small.texts and small.landed and not small.armed
    assert small.reached[-1] < len(missions[0].bundle.mission) - 1  # it left the mission
    assert max(p.alt_m for p in small.track) == pytest.approx(15.0)  # RTL_ALT before turning home
    assert math.hypot(small.x, small.y) < 0.5  # landed at home (the refill point), the tracking lag apart


def test_the_battery_drains_with_flight_time_and_the_vehicle_returns(split_job):
    spec, _, _, _, missions = split_job
    fm, _, _ = fly(spec, missions[1].bundle, battery_s=60.0)
    assert fm.rtl_reason == "battery empty" and "battery empty: RTL" in fm.texts
    assert fm.landed and not fm.armed and fm.battery_left_s < 0.0  # the way home is flown on the reserve
    assert fm.track[-1].t_s > 60.0
    fm.refill()
    assert fm.battery_left_s == 60.0 and fm.tank_left_l == pytest.approx(0.3)
