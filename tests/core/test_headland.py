"""Headland rounds and swath overlap: geometry, the route they join, and what the coverage module says."""

import math
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon, box

from gcs_planner.core.headland import cut, filleted_loop, headland_rounds, loop_from, reversed_path
from gcs_planner.core.obstacles import Zone
from gcs_planner.core.planner import Problem, pass_lines
from gcs_planner.core.route import plan_route
from gcs_planner.core.segments import Arc, path_length, sample_path
from gcs_planner.core.vehicle import VehicleLimits
from gcs_planner.errors import InputError, PlanningError
from gcs_planner.pipeline import Stages, plan_mission
from gcs_planner.spec import load_mission
from tests.checkers import assert_inside, assert_path_clears_zones, assert_tangent_continuous, assert_turn_radius
from tests.conftest import MISSIONS

RECT = MISSIONS / "coverage" / "rect_60x40.toml"
L_FIELD = Polygon([(0, 0), (60, 0), (60, 30), (30, 30), (30, 60), (0, 60)])
CIRCLE = Polygon(np.column_stack([50 * np.cos(a := np.linspace(0, 2 * np.pi, 400, endpoint=False)), 50 * np.sin(a)]))
TRIANGLE = Polygon([(0, 0), (100, 0), (20, 30)])  # a 20 degree corner


def _closed(segs):
    assert math.dist(segs[-1].end, segs[0].start) < 1e-9
    assert_tangent_continuous(list(segs) + [segs[0]])


@pytest.mark.parametrize("field", [box(0, 0, 60, 40), L_FIELD, CIRCLE, TRIANGLE], ids=["rect", "L", "circle", "tri"])
@pytest.mark.parametrize("rz", [2.0, 6.0])
def test_rounds_are_closed_smooth_loops_never_tighter_than_the_turn_radius(field, rz):
    rounds, _ = headland_rounds(field, 2, 4.0, rz, lambda segs: True)
    assert rounds
    for r in rounds:
        _closed(r.segments)
        assert_turn_radius(r.segments, rz)
        assert all(s.radius_m == pytest.approx(rz) for s in r.segments if isinstance(s, Arc))


def test_rounds_lie_half_a_spacing_then_a_spacing_further_inside_the_edge():
    field = box(0, 0, 60, 40)
    rounds, notes = headland_rounds(field, 2, 4.0, 2.0)  # no corner loops: filleted corners
    assert notes == [] and [r.offset_m for r in rounds] == [2.0, 6.0]
    for r in rounds:
        line = LineString(sample_path(r.segments, 0.01))
        assert field.exterior.distance(line) == pytest.approx(r.offset_m, abs=1e-6)
        assert line.hausdorff_distance(field.buffer(-r.offset_m, join_style="mitre").exterior) < 0.42 * 2.0 + 1e-3


def test_corner_loops_reach_the_corner_and_fall_back_to_arcs_where_not_allowed():
    field = box(0, 0, 60, 40)
    looped, _ = headland_rounds(field, 1, 4.0, 2.0, lambda segs: True)
    big = [s for s in looped[0].segments if isinstance(s, Arc) and abs(s.sweep_rad) > math.pi]
    assert len(big) == 4  # a 270 degree loop at each corner
    path = LineString(sample_path(looped[0].segments, 0.01))
    assert path.distance(Point(2.0, 2.0)) < 1e-6  # flown over the corner's own point, r_p from both edges
    refused, _ = headland_rounds(field, 1, 4.0, 2.0, lambda segs: False)
    assert not [s for s in refused[0].segments if isinstance(s, Arc) and abs(s.sweep_rad) > math.pi]


def test_a_round_that_cannot_follow_the_field_is_left_out_with_a_reason():
    rounds, notes = headland_rounds(L_FIELD, 3, 4.0, 6.0)
    assert [r.number for r in rounds] == [1, 2]
    assert notes and "round 3" in notes[0] and "turn radius" in notes[0]
    rounds, notes = headland_rounds(box(0, 0, 10, 10), 3, 4.0, 2.0)
    assert [r.number for r in rounds] == [1] and len(notes) == 2 and all("nothing" in n for n in notes)


def test_loop_from_reversed_path_and_cut_fly_the_same_loop():
    (r,) = headland_rounds(L_FIELD, 1, 4.0, 3.0)[0]
    loop = [(s, True) for s in r.segments]
    for at in (0.0, 11.3, r.length_m - 0.5):
        segs = [s for s, _ in loop_from(loop, at)]
        _closed(segs)
        assert path_length(segs) == pytest.approx(r.length_m)
    back = [s for s, _ in reversed_path(loop)]
    _closed(back)
    assert path_length(back) == pytest.approx(r.length_m)
    part = [s for s, _ in cut(loop, 5.5, 70.25)]
    assert (
        path_length(part) == pytest.approx(64.75) and math.dist(part[0].start, loop_from(loop, 5.5)[0][0].start) < 1e-9
    )
    assert_tangent_continuous(part)
    assert filleted_loop(Polygon([(0, 0), (1, 0), (0.5, 0.2)]), 5.0) is None


def _problem(**kw):
    base = dict(field=box(0, 0, 60, 40), pass_angle_rad=math.pi / 2, spray_radius_m=2.0, turn_radius_m=2.0)
    return Problem(**base, zones=kw.pop("zones", ()), margin_m=4.0, **kw)


def test_overlap_spaces_the_lines_closer_and_keeps_the_outer_ones_half_a_swath_inside():
    plain = pass_lines(_problem())
    assert [p.start[0] for p in plain] == [2.0 + 4.0 * k for k in range(15)]
    lapped = pass_lines(_problem(swath_overlap_pct=10.0))
    xs = [p.start[0] for p in lapped]
    assert xs[0] == pytest.approx(2.0) and xs[-1] == pytest.approx(58.0)
    assert np.allclose(np.diff(xs)[:-1], 3.6)  # the last gap closes what is left over
    assert len(lapped) == 17


def test_with_a_headland_the_passes_end_on_the_innermost_round_and_start_a_spacing_inside_it():
    problem = _problem(headland_passes=2, swath_overlap_pct=10.0)
    passes = pass_lines(problem)
    inner = problem.headland_inset_m
    assert inner == pytest.approx(1.8 + 3.6)
    assert passes[0].start[0] == pytest.approx(inner + 3.6)
    assert min(min(p.start[1], p.end[1]) for p in passes) == pytest.approx(inner)
    assert max(max(p.start[1], p.end[1]) for p in passes) == pytest.approx(40.0 - inner)


@pytest.mark.parametrize("first", [True, False])
def test_the_route_flies_the_rounds_connected_clear_of_every_zone(first):
    zones = (Zone("pole", (30.0, 1.0), 1.2), Zone("tree", (25.0, 20.0), 2.0))
    problem = _problem(headland_passes=2, swath_overlap_pct=10.0, headland_first=first, zones=zones)
    limits = VehicleLimits.from_cruise(4.0, 2.0, 8.0)
    route = plan_route(problem, limits)
    segs = [r.segment for r in route.segments]
    assert_tangent_continuous(segs)
    for r in route.segments:  # slowed turns may be tighter: never tighter than their speed allows
        if isinstance(r.segment, Arc):
            assert r.segment.radius_m >= limits.radius_at(r.speed_m_s) - 1e-9
    xy = np.vstack([s.sample(0.02) for s in segs])
    assert_path_clears_zones(xy, zones)
    assert_inside(xy, problem.flight_area)
    kinds = [(r.kind, r.pass_index) for r in route.segments]
    headland = sorted({k for kind, k in kinds if kind == "pass" and k >= len(route.plan.passes)})
    assert len(headland) == 2 and route.notes == ()  # both rounds flown, round 1 round the pole at the edge
    on_round_1 = [r for r in route.segments if r.pass_index == headland[0 if first else 1]]
    near_pole = [r for r in route.segments if r.segment.distance_to((30.0, 1.0)) < 1.2 + 2.0]
    assert near_pole and not any(r.spraying for r in near_pole)  # gone round with the spray off
    assert sum(r.segment.length_m for r in on_round_1) > 150.0  # the rest of the round is sprayed
    first_pass = next(i for i, (kind, k) in enumerate(kinds) if kind == "pass" and k < len(route.plan.passes))
    on_headland = [i for i, (kind, k) in enumerate(kinds) if kind == "pass" and k in headland]
    assert (max(on_headland) < first_pass) if first else (min(on_headland) > first_pass)


def test_headland_and_overlap_are_in_the_coverage_figures():
    spec = load_mission(RECT)
    plain = replace(
        spec, field=replace(spec.field, headland_passes=0), vehicle=replace(spec.vehicle, swath_overlap_pct=0)
    )
    p0, p1 = plan_mission(plain), plan_mission(spec)
    assert p0.coverage.coverage_pct == pytest.approx(100.0) and p0.coverage.overlap_area_m2 == pytest.approx(0.0)
    assert p1.coverage.coverage_pct == pytest.approx(100.0, abs=1e-6)
    # every swath is 4 m wide and 3.6 m from the next: the extra layers are measured, not assumed
    assert p1.coverage.overlap_area_m2 > 0.4 * 40 * 10
    sprayed_idx = {r.pass_index for r in p1.route.segments if r.spraying}
    assert len(sprayed_idx) == len(p1.route.plan.passes) + 1  # the round is sprayed as a pass of its own


def test_a_headland_that_leaves_no_single_pass_area_is_refused_with_the_key():
    waist = Polygon([(0, 0), (40, 0), (40, 40), (22, 40), (22, 5), (18, 5), (18, 40), (0, 40)])  # a U
    for n, what in ((2, "2 separate areas"), (3, "no room")):
        problem = Problem(waist, math.pi / 2, 2.0, 2.0, (), 4.0, headland_passes=n)
        with pytest.raises(PlanningError, match=what) as err:
            problem.pass_region()
        assert err.value.key == "[field] headland_passes"


def test_a_split_job_refuses_a_headland_with_a_one_line_reason():
    spec = load_mission(RECT)
    spec = replace(spec, vehicle=replace(spec.vehicle, flight_time_min=5.0))
    with pytest.raises(InputError, match=r"headland_passes.*not supported yet"):
        Stages(spec).sorties(Stages(spec).plan().route)
