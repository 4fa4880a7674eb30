"""Sorties: every one within tank, endurance and items; few of them; the spray joined exactly at breakpoints."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from gcs_planner.core.coverage import measure_coverage
from gcs_planner.core.pace import route_pace
from gcs_planner.core.sorties import Application, SortieBuilder, SortieLimits, plan_sorties
from gcs_planner.errors import InputError
from gcs_planner.pipeline import Stages
from gcs_planner.spec import parse_mission
from tests.conftest import ROOT

JOBS = {  # mission file: (tank_l, flight_time_min), at 10 L/ha
    "twenty_ha.toml": (20.0, 12.0),
    "pond.toml": (1.0, 2.0),
    "rotated_quad.toml": (1.0, 2.0),
    "farmyard.toml": (2.0, 3.0),
}


def job_data(name: str, tank_l: float, flight_time_min: float) -> dict:
    data = tomllib.loads((ROOT / "missions" / name).read_text())
    data.get("mission", {}).pop("mission_capacity", None)  # the autopilot's own 650 items
    data["spray"] = {"rate_l_ha": 10.0}
    data["vehicle"].update(tank_l=tank_l, flight_time_min=flight_time_min)
    return data


@pytest.fixture(scope="module", params=sorted(JOBS))
def job(request):
    name = request.param
    spec = parse_mission(job_data(name, *JOBS[name]), name)
    stages = Stages(spec)
    planned = stages.plan()
    sorties = stages.sorties(planned.route)
    return name, spec, stages, planned, sorties, stages.sortie_missions(sorties)


def test_every_sortie_fits_tank_endurance_and_items_and_validates(job):
    name, spec, _, _, sorties, missions = job
    tank, minutes = JOBS[name]
    app = spec.application()
    assert len(sorties.sorties) >= 2
    for m in missions:
        s = m.sortie
        assert app.litres(s.sprayed_m) <= tank + 1e-9, (name, s.number)
        assert s.flight_time_s <= 60.0 * minutes + 1e-9, (name, s.number)
        assert m.bundle is not None and len(m.bundle.mission) <= 650 == spec.profile().mission_capacity
        assert s.items == len(m.bundle.mission)
        assert m.findings == (), (name, s.number, [str(f) for f in m.findings])
        r = s.route
        assert r.home == sorties.refill
        assert math.dist(r.segments[0].segment.start, sorties.refill) < 1e-6
        assert math.dist(r.segments[-1].segment.end, sorties.refill) < 1e-6


def test_no_two_neighbouring_sorties_fit_as_one(job):
    """Few sorties: at least the lower bound, and no two in a row could be flown as one.

    (This was "at most one over the lower bound" while sortie times were taken at cruise speed;
    flown at ArduCopter's pace, the turns and transits of every sortie take a fifth to a third of
    its endurance, which the bound (work time over endurance) leaves out: twenty_ha is 14 sorties
    against a bound of 11.)"""
    name, spec, stages, planned, sorties, _ = job
    assert sorties.lower_bound <= len(sorties.sorties), name
    if name == "twenty_ha.toml":
        assert sorties.lower_bound == 11  # 202.9 L over a 20 L tank
    limits = spec.sortie_limits(None)
    builder = SortieBuilder(planned.route, stages.problem, sorties.refill, limits, spec.application(), None)
    mergeable = []
    for a, b in zip(sorties.sorties, sorties.sorties[1:]):
        end_on = builder.work.piece_at(b.work_m[1] - 1e-6)
        over = builder.fits(builder.build_span(0, a.work_m[0], b.work_m[1], end_on))
        if over.litres <= 1e-9 and over.seconds <= 1e-9:
            mergeable.append(a.number)
    # the split ends a sortie at a pass end rather than inside a pass when its estimate says that
    # costs no sortie: at most one sortie is lost that way
    assert len(mergeable) <= 1, (name, mergeable)


def test_no_strip_skipped_or_sprayed_twice_at_a_breakpoint(job):
    """The sorties' spraying pieces together cover exactly what the whole route's do."""
    name, spec, stages, planned, sorties, _ = job
    problem = stages.problem
    whole = [(r.pass_index or 0, r.segment) for r in planned.route.segments if r.spraying]
    joined = [piece for s in sorties.sorties for piece in s.spraying_pieces]
    a = measure_coverage(problem.field, stages.target, whole, problem.spray_radius_m)
    b = measure_coverage(problem.field, stages.target, joined, problem.spray_radius_m)
    assert b.skip_area_m2 == pytest.approx(a.skip_area_m2, abs=1e-3), name
    assert b.overlap_area_m2 == pytest.approx(a.overlap_area_m2, abs=1e-3), name
    total = sum(s.sprayed_m for s in sorties.sorties)
    assert total == pytest.approx(sum(seg.length_m for _, seg in whole), abs=1e-6)
    # consecutive sorties meet where one's work ends and the next one's starts (a turn between at a pass end)
    for p, q in zip(sorties.sorties, sorties.sorties[1:]):
        assert q.work_m[0] >= p.work_m[1] - 1e-9


def test_a_sortie_entering_mid_pass_has_the_pump_on_at_the_breakpoint():
    spec = parse_mission(job_data("pond.toml", 1.0, 4.0), "pond.toml")  # the tank, not the time, ends sorties
    stages = Stages(spec)
    planned = stages.plan()
    job = stages.sorties(planned.route)
    lead = spec.vehicle.speed_m_s * spec.vehicle.pump_latency_s
    latency = spec.vehicle.pump_latency_s
    mid = [s for s in job.sorties[1:] if not _starts_at_pass_start(s)]
    assert mid, "pond with a 1 L tank splits inside a pass"
    for s in mid:
        segs = s.route.segments
        first = next(i for i, r in enumerate(segs) if r.spraying)
        before = segs[:first]
        assert all(not r.spraying for r in before)
        assert before[-1].kind == "pass" and before[-1].segment.end == segs[first].segment.start
        # the run-in is straight along the pass before the breakpoint, the pump on before it by what
        # the vehicle flies in the pump's latency at its pace there (below cruise: it is still
        # accelerating), so that the spray starts at the breakpoint
        pump_on_m = sum(r.segment.length_m for r in before if r.pump)
        assert 0.1 * lead < pump_on_m < lead
        flown, owner = route_pace(list(segs), spec.pace_limits())
        cmd = next(i for i, r in enumerate(segs) if r.pump) - 1  # the piece whose end has the command
        at = flown.reached_s[np.flatnonzero(owner == cmd)[-1]] + latency
        # metres along the legs to the breakpoint (no waypoint there: the line is flown through)
        to_breakpoint = flown.length_m[owner <= cmd].sum() + sum(r.segment.length_m for r in segs[cmd + 1 : first])
        assert float(flown.distance_at(np.array([at]))[0]) == pytest.approx(to_breakpoint, abs=0.05)
        run_in = [r for r in before if r.kind == "pass"]
        assert sum(r.segment.length_m for r in run_in) >= lead + spec.vehicle.speed_m_s**2 / (2 * 2.0) - 1e-6
        headings = {round(r.segment.start_heading_rad, 9) for r in run_in}
        assert len(headings) == 1


def _starts_at_pass_start(s) -> bool:
    starts = {pp.pass_.start for pp in s.route.plan.passes}
    first = next(r for r in s.route.segments if r.spraying)
    return any(math.dist(first.segment.start, p) < 1e-6 for p in starts)


def test_without_tank_or_endurance_the_job_is_one_mission():
    data = tomllib.loads((ROOT / "missions" / "pond.toml").read_text())
    data["spray"] = {"rate_l_ha": 10.0}
    spec = parse_mission(data, "pond.toml")
    stages = Stages(spec)
    assert not spec.split_into_sorties and stages.sorties(stages.plan().route) is None


def test_litres_follow_rate_swath_and_length():
    app = Application(10.0, 7.0)
    assert app.flow_l_s(6.0) == pytest.approx(10.0 * 7.0 * 6.0 / 10_000)
    assert app.litres(10_000 / 7.0) == pytest.approx(10.0)  # one hectare


def test_a_refill_point_outside_the_flight_area_is_refused():
    data = job_data("pond.toml", *JOBS["pond.toml"])
    data["mission"]["refill"] = [5000.0, 5000.0]
    spec = parse_mission(data, "pond.toml")
    stages = Stages(spec)
    with pytest.raises(InputError, match=r"\[mission\] refill"):
        stages.sorties(stages.plan().route)


def test_a_refill_point_elsewhere_starts_and_ends_every_sortie():
    data = job_data("pond.toml", *JOBS["pond.toml"])
    spec = parse_mission(data, "pond.toml")
    stages = Stages(spec)
    route = stages.plan().route
    area = stages.problem.flight_area
    refill = tuple(float(c) for c in np.asarray(area.exterior.coords)[0])
    inside = (refill[0] * 0.999 + area.centroid.x * 0.001, refill[1] * 0.999 + area.centroid.y * 0.001)
    limits = SortieLimits(litres=1.0, flight_time_s=120.0, pump_lead_m=1.8)
    job = plan_sorties(route, stages.problem, limits, refill=inside, application=spec.application())
    for s in job.sorties:
        assert math.dist(s.route.segments[0].segment.start, inside) < 1e-6
        assert math.dist(s.route.segments[-1].segment.end, inside) < 1e-6
        assert s.flight_time_s <= 120.0 + 1e-9
