"""Resume: after a stop at an item in the middle of a spraying leg, the flown part and the resumed
mission together spray what the unbroken plan sprays: the same skip and overlap, measured by the
coverage module (to the 1 cm of the items' degE7 positions across the swath)."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from gcs_planner.core.coverage import measure_coverage
from gcs_planner.core.segments import Line, split_segment
from gcs_planner.core.work import distances_along
from gcs_planner.errors import InputError
from gcs_planner.pipeline import Stages
from gcs_planner.spec import parse_mission
from tests.conftest import ROOT

# 1 cm (degE7 rounding of the item's position) along the route, across a swath of at most 7 m
AREA_TOL_M2 = 0.1


def stages_of(name: str, **vehicle) -> Stages:
    data = tomllib.loads((ROOT / "missions" / name).read_text())
    data["spray"] = {"rate_l_ha": 10.0}
    data["vehicle"].update(vehicle)
    return Stages(parse_mission(data, name))


def mid_spray_items(route, items, frame, count=3):
    """(item seq, flown metres) of waypoints at the end of a straight spraying piece of a pass that
    the next piece goes on spraying: stops in the middle of a spraying leg (found without the code
    under test: by position)."""
    segs = route.segments
    starts = np.concatenate(([0.0], np.cumsum([r.segment.length_m for r in segs])))
    xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg) for it in items]))
    out = []
    for i in range(len(segs) - 1):
        a, b = segs[i], segs[i + 1]
        if a.kind == b.kind == "pass" and a.spraying and b.spraying and isinstance(a.segment, Line):
            gaps = np.hypot(*(xy - np.array(a.segment.end)).T)
            near = [k for k in np.flatnonzero(gaps < 0.05) if items[k].has_position]
            if near and 0 < near[0] < len(items) - 1:
                out.append((int(near[0]), float(starts[i + 1])))
    assert out, "the field has no straight spraying piece followed by more spraying"
    step = max(1, len(out) // count)
    return out[::step][:count]


def flown_part(route, flown_m):
    pieces, d0 = [], 0.0
    for r in route.segments:
        length = r.segment.length_m
        if d0 >= flown_m - 1e-9:
            break
        if r.spraying:
            seg = r.segment if d0 + length <= flown_m + 1e-9 else split_segment(r.segment, flown_m - d0)[0]
            pieces.append((r.pass_index or 0, seg))
        d0 += length
    return pieces


def check_joins(stages, route, res, flown_m):
    p = stages.problem
    whole = [(r.pass_index or 0, r.segment) for r in route.segments if r.spraying]
    joined = flown_part(route, flown_m) + res.resumed.sortie.spraying_pieces
    a = measure_coverage(p.field, stages.target, whole, p.spray_radius_m)
    b = measure_coverage(p.field, stages.target, joined, p.spray_radius_m)
    assert b.skip_area_m2 == pytest.approx(a.skip_area_m2, abs=AREA_TOL_M2)
    assert b.overlap_area_m2 == pytest.approx(a.overlap_area_m2, abs=AREA_TOL_M2)


@pytest.mark.parametrize("name", ["pond.toml", "farmyard.toml"])
def test_a_stop_mid_pass_resumes_with_no_gap_and_no_double_dose(name):
    stages = stages_of(name)
    planned = stages.plan()
    frame = stages.spec.frame()
    for seq, flown_m in mid_spray_items(planned.route, planned.bundle.mission, frame):
        res = stages.resume(seq)
        assert res.flown_m == pytest.approx(flown_m, abs=0.02)
        assert res.mission.findings == (), [str(f) for f in res.mission.findings]
        assert res.mission.bundle is not None
        check_joins(stages, planned.route, res, flown_m)
        _enters_on_the_line_at_speed(stages, res)


def _enters_on_the_line_at_speed(stages, res):
    """The spray restarts where it stopped, after a dry run-in along the route's own pass with the
    pump switched on its latency ahead (it may go off again before the spray starts when the
    stretch left is shorter than the latency), at the planned speed."""
    v = stages.spec.vehicle
    segs = res.resumed.sortie.route.segments
    first = next(i for i, r in enumerate(segs) if r.spraying)
    before = segs[:first]
    assert before[-1].kind == "pass" and not any(r.spraying for r in before)
    run_in = res.resumed.at_m - res.resumed.entry_m
    assert sum(r.segment.length_m for r in before if r.kind == "pass") == pytest.approx(run_in, abs=1e-6)
    needed = v.speed_m_s**2 / (2 * v.limits().max_accel_m_s2) + v.speed_m_s * v.pump_latency_s
    on_pass = [r for r in before if r.kind == "pass"]
    from_pass_start = min(math.dist(on_pass[0].segment.start, pp.pass_.start) for pp in route_passes(res)) < 1e-6
    assert run_in >= needed - 1e-6 or from_pass_start  # shorter only when the pass itself is shorter before it
    # the pump's lead: switched on what the vehicle flies in the pump's latency at its pace there, at
    # most the cruise speed's worth (none where it is a few centimetres: the command goes to the switch)
    lead = sum(r.segment.length_m for r in before if r.pump)
    assert 0.0 <= lead <= v.speed_m_s * v.pump_latency_s + 1e-6
    assert segs[first].speed_m_s == pytest.approx(before[-1].speed_m_s)


def route_passes(res):
    return res.resumed.sortie.route.plan.passes


def test_a_split_job_resumes_inside_its_sortie_to_that_sorties_end():
    stages = stages_of("pond.toml", tank_l=1.0, flight_time_min=2.0)
    planned = stages.plan()
    job = stages.sorties(planned.route)
    assert len(job.sorties) >= 3
    k = 2
    m = stages.sortie(k)
    seq, flown_m = mid_spray_items(m.sortie.route, m.bundle.mission, stages.spec.frame(), count=1)[0]
    res = stages.resume(seq, k)
    assert res.resumed.sortie.work_m[1] == m.sortie.work_m[1]
    assert res.mission.findings == ()
    check_joins(stages, m.sortie.route, res, flown_m)
    litres = stages.spec.application().litres(res.resumed.sortie.sprayed_m)
    assert litres <= 1.0 + 1e-9


def test_a_stop_at_a_pass_end_restarts_at_the_next_pass_start():
    stages = stages_of("pond.toml")
    planned = stages.plan()
    segs = planned.route.segments
    i = next(i for i in range(1, len(segs) - 1) if segs[i].kind == "pass" and segs[i + 1].kind != "pass")
    xy = stages.spec.frame().to_local(np.array([(it.lat_deg, it.lon_deg) for it in planned.bundle.mission]))
    gap = np.hypot(*(xy - np.array(segs[i].segment.end)).T)
    seq = int(np.argmin(gap))  # the pass end's own waypoint (a pump command may lie a few cm before it)
    assert gap[seq] < 0.05
    res = stages.resume(seq)
    assert res.resumed.entry_m == res.resumed.at_m  # a pass start: no run-in needed
    first = next(r for r in res.resumed.sortie.route.segments if r.spraying)
    starts = [pp.pass_.start for pp in planned.route.plan.passes]
    assert min(math.dist(first.segment.start, s) for s in starts) < 1e-6


def test_nothing_left_and_bad_items_are_input_errors():
    stages = stages_of("pond.toml")
    n = len(stages.plan().bundle.mission)
    with pytest.raises(InputError, match=r"--from-item: item \d+: nothing is left to spray"):
        stages.resume(n - 1)
    with pytest.raises(InputError, match=rf"--from-item: expected an item number 0 to {n - 1}, got {n}"):
        stages.resume(n)
    split = stages_of("pond.toml", tank_l=1.0)
    with pytest.raises(InputError, match=r"--sortie: missing \(the job is \d+ sorties"):
        split.resume(5)


def test_distances_along_follow_the_waypoints_in_order():
    square = [Line((0, 0), (10, 0)), Line((10, 0), (10, 10)), Line((10, 10), (0, 10)), Line((0, 10), (0, 0))]
    pts = np.array([[10, 0], [10, 5], [0, 10], [0, 0]], dtype=float)
    assert distances_along(square, pts, 0.1).tolist() == [10.0, 15.0, 30.0, 40.0]  # (0, 0) again: at the end
    with pytest.raises(ValueError, match="point 1"):
        distances_along(square, np.array([[5, 0], [5, 5]], dtype=float), 0.1)


def leg_item(items, xy, seg):
    """The item at ``seg``'s start whose next waypoint is at its end (None: not a leg of the mission)."""
    located = [k for k, it in enumerate(items) if it.has_position]
    for a, b in zip(located, located[1:]):
        if math.dist(xy[a], seg.start) < 0.05 and math.dist(xy[b], seg.end) < 0.05:
            return a
    return None


def long_spraying_leg(route, items, frame):
    """(item at the leg's start, the leg's midpoint (lat, lon), flown metres there): a straight
    spraying leg of at least 10 m between two waypoints."""
    segs = route.segments
    starts = np.concatenate(([0.0], np.cumsum([r.segment.length_m for r in segs])))
    xy = frame.to_local(np.array([(it.lat_deg, it.lon_deg) for it in items]))
    for i, r in enumerate(segs):
        if r.spraying and r.kind == "pass" and isinstance(r.segment, Line) and r.segment.length_m > 10:
            n = leg_item(items, xy, r.segment)
            if n is not None:
                (mx, my) = np.add(r.segment.start, r.segment.end) / 2
                lat, lon = frame.to_geo(np.array([[mx, my]]))[0]
                return n, (float(lat), float(lon)), float(starts[i] + r.segment.length_m / 2)
    raise AssertionError("no long spraying leg")


def test_a_stop_between_waypoints_resumes_from_the_vehicles_position():
    stages = stages_of("pond.toml")
    planned = stages.plan()
    frame = stages.spec.frame()
    seq, here, flown_m = long_spraying_leg(planned.route, planned.bundle.mission, frame)
    res = stages.resume(seq, position=here)
    assert res.by_position and res.flown_m == pytest.approx(flown_m, abs=0.02)
    check_joins(stages, planned.route, res, flown_m)
    by_item = stages.resume(seq)  # the item alone: the leg's first half is sprayed again
    assert not by_item.by_position and by_item.flown_m < flown_m - 5.0
    elsewhere = frame.to_geo(np.array([planned.route.home]))[0]  # it flew home: the position says nothing
    assert not stages.resume(seq, position=(float(elsewhere[0]), float(elsewhere[1]))).by_position
