"""Polygon obstacles and holes: kept out by their outline, cut out of the passes, flown by cells."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

from gcs_planner.core.cells import along_sweep, cut_zone_indices
from gcs_planner.core.clearance import ClearanceChecker
from gcs_planner.core.coverage import measure_coverage
from gcs_planner.core.obstacles import Zone, grown_outline
from gcs_planner.core.segments import Line
from gcs_planner.errors import InputError
from gcs_planner.mission.validate import validate_bundle
from gcs_planner.pipeline import Stages, checks_for
from gcs_planner.spec import load_mission
from tests.checkers import assert_path_clears_zones

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


@pytest.fixture(scope="module")
def ditch():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spec = load_mission(MISSIONS / "ditch.toml")
    stages = Stages(spec)
    return spec, stages, stages.plan()


def _geometric_minimum(shape: Polygon, grow_m: float, rz: float) -> float:
    """The least a planner can leave unsprayed round a polygon obstacle whose passes end at it
    (passes run north, the obstacle is north-south convex): the obstacle grown by its distances
    (round corners), plus a turn radius beyond it along the passes on both sides, over its width."""
    keep = shape.buffer(grow_m, quad_segs=64)
    x0, _, x1, _ = keep.bounds
    return keep.area + 2.0 * rz * (x1 - x0)


def test_ditch_and_l_shaped_barn_leave_at_most_10_pct_more_than_the_geometric_minimum(ditch):
    spec, _, planned = ditch
    field = Polygon(spec.field.polygon)
    pieces = [(r.pass_index or 0, r.segment) for r in planned.route.segments if r.spraying]
    unsprayed = measure_coverage(field, field, pieces, spec.vehicle.spray_radius_m).skip
    v = spec.vehicle
    grow = v.safety_distance_m + v.tracking_margin_m + v.corner_allowance_m
    rz = v.limits().turn_radius_m
    by = {o.name: o for o in spec.obstacles}
    for name in ("ditch", "barn"):
        shape = Polygon(by[name].polygon)
        minimum = _geometric_minimum(shape, grow, rz)
        near = unsprayed.intersection(shape.buffer(grow + rz + 6.0)).area
        assert minimum <= near <= 1.10 * minimum, f"{name}: {near:.1f} m^2 unsprayed, minimum {minimum:.1f}"
    # the old model: the ditch's 100 m enclosing circle alone was 3.2 ha
    assert unsprayed.area < 0.15 * math.pi * 100.0**2


def test_ditch_route_clears_the_outlines_and_the_mission_validates(ditch):
    spec, _, planned = ditch
    problem = spec.problem()
    assert {problem.zones[i].name for i in problem.cut_zones} == {"ditch", "barn"}
    assert_path_clears_zones(planned.route.sampled(0.02)[0], problem.zones)
    checker = ClearanceChecker(problem.zones, problem.flight_area)
    assert checker.zone_violation([r.segment for r in planned.route.segments]) is None
    assert planned.bundle is not None
    assert validate_bundle(planned.bundle, checks_for(spec)) == []


def test_ditch_area_lines_are_honest(ditch):
    _, stages, planned = ditch
    areas = stages.areas(planned.route, planned.coverage)
    assert areas.field_m2 == pytest.approx(60000.0)
    assert areas.kept_out_m2 == pytest.approx(areas.field_m2 - planned.coverage.target_m2, abs=1e-6)
    assert areas.kept_out_m2 < 1.5 * areas.obstacles_grown_m2
    assert areas.field_coverage_pct < planned.coverage.coverage_pct
    assert not areas.warning


def test_checker_sees_the_outline_not_the_enclosing_circle():
    ditch = Zone("ditch", (0.0, 0.0), 50.1, grown_outline(LineString([(-50, 0), (50, 0)]).buffer(1.0, 2), 0.0))
    checker = ClearanceChecker([ditch], Polygon([(-100, -100), (100, -100), (100, 100), (-100, 100)]))
    beside = [Line((-40.0, 1.5), (40.0, 1.5))]  # inside the circle, outside the outline
    across = [Line((10.0, -20.0), (10.0, 20.0))]
    assert checker.zone_violation(beside) is None
    hit = checker.zone_violation(across)
    assert hit is not None and hit.zone_index == 0 and hit.clearance_m == pytest.approx(-1.0, abs=1e-6)


def test_along_sweep_is_the_minkowski_sum_with_the_segment():
    barn = Polygon([(0, 0), (40, 0), (40, 12), (12, 12), (12, 40), (0, 40)])
    swept = along_sweep(barn, (0.0, 1.0), 3.0)
    # north-south convex: the sum adds 2 x 3 m over the 40 m width
    assert swept.area == pytest.approx(barn.area + 2 * 3.0 * 40.0)
    assert swept.contains(Point(30, 14.9)) and not swept.contains(Point(30, 15.1))


def test_compact_small_polygons_keep_the_circle_detour_long_ones_are_cut():
    shed = Zone("shed", (0.0, 0.0), 2.2, ((-1.5, -1.5), (1.5, -1.5), (1.5, 1.5), (-1.5, 1.5)))
    wall = Zone("wall", (0.0, 0.0), 4.0, ((-4, -0.2), (4, -0.2), (4, 0.2), (-4, 0.2)))
    barn = Zone("barn", (0.0, 0.0), 30.0, ((-20, -20), (20, -20), (20, 20), (-20, 20)))
    assert cut_zone_indices([shed, wall, barn, Zone("tree", (5.0, 5.0), 1.0)], 2.0) == {1, 2}


SMALL = """
schema = 1
[field]
polygon = [[0, 0], [80, 0], [80, 60], [0, 60]]
pass_angle_deg = 90
[vehicle]
spray_radius = 2.0
speed = 4.0
min_turn_radius = 2.0
max_lateral_accel = 8.0
[[obstacles]]
name = "ditch"
line = [[20, 30], [60, 30]]
width = 2.0
"""


def test_area_warning_fires_when_a_polygon_zone_falls_back_to_its_enclosing_circle(tmp_path):
    (tmp_path / "m.toml").write_text(SMALL)
    stages = Stages(load_mission(tmp_path / "m.toml"))
    cut_route, cut_cov = stages.sprayed(stages.route())
    assert stages.areas(cut_route, cut_cov).warning is None
    circle = Stages(stages.spec)
    circle.problem = replace(circle.problem, cut_polygons=False)  # the old model: a 21 m circle
    circle_route, circle_cov = circle.sprayed(circle.route())
    areas = circle.areas(circle_route, circle_cov)
    assert areas.warning is not None and "left unsprayed" in areas.warning, areas
    cut = stages.areas(cut_route, cut_cov)
    assert areas.unsprayed_near_cut_m2 > 2 * cut.unsprayed_near_cut_m2
    assert areas.field_coverage_pct < cut.field_coverage_pct - 10.0  # 77 % against 94 %
    assert_path_clears_zones(circle_route.sampled(0.02)[0], circle.problem.zones)


def test_polygon_obstacle_keys_are_checked_with_one_line(tmp_path):
    base = SMALL.split("[[obstacles]]")[0]
    cases = {
        'name = "a"\ncenter = [5, 5]\nradius = 1\npolygon = [[1, 1], [2, 1], [2, 2]]': "obstacles[0].polygon",
        'name = "a"\nline = [[1, 1], [9, 1]]': "obstacles[0].width",
        'name = "a"\npolygon = [[0, 0], [4, 4], [4, 0], [0, 4]]': "obstacles[0].polygon",
        'name = "a"\npolygon = [[1, 1], [2, 1], [2, 2]]\nwidth = 3': "obstacles[0].width",
        'name = "a"': "obstacles[0].center",
    }
    for body, where in cases.items():
        (tmp_path / "m.toml").write_text(base + "[[obstacles]]\n" + body + "\n")
        with pytest.raises(InputError) as exc:
            load_mission(tmp_path / "m.toml")
        assert where in str(exc.value) and "\n" not in str(exc.value), body


def test_flown_clearance_of_a_polygon_zone_is_to_its_outline():
    from gcs_planner.track import flown_clearance

    ditch = Zone("ditch", (0.0, 0.0), 10.1, ((-10, -1), (10, -1), (10, 1), (-10, 1)))
    beside, across = np.array([[-5.0, 3.0], [5.0, 3.0]]), np.array([[0.0, -5.0], [0.0, 5.0]])
    (c,) = flown_clearance(beside, np.array([0.0, 10.0]), [ditch])
    assert c.clearance_m == pytest.approx(2.0)  # the enclosing circle would say 7 m inside
    (c,) = flown_clearance(across, np.array([0.0, 10.0]), [ditch])
    assert c.clearance_m == pytest.approx(-1.0) and c.t_s == pytest.approx(5.0)


def test_arc_segment_distance_is_exact_against_dense_sampling():
    from gcs_planner.core.outline_distance import arc_segment_distance
    from gcs_planner.core.segments import Arc

    rng = np.random.default_rng(7)
    for _ in range(200):
        c = tuple(rng.uniform(-5, 5, 2))
        arc = Arc(c, float(rng.uniform(0.5, 4)), float(rng.uniform(-np.pi, np.pi)), float(rng.uniform(-5, 5)))
        a, b = tuple(rng.uniform(-8, 8, 2)), tuple(rng.uniform(-8, 8, 2))
        pts = np.vstack([arc.sample(1e-7), [arc.end]])
        sampled = float(shapely.distance(LineString([a, b]), shapely.points(pts)).min())
        exact = arc_segment_distance(arc, a, b)
        assert exact <= sampled + 1e-9 and sampled - exact < 1e-3, (arc, a, b, exact, sampled)


def test_a_polygon_zone_that_cannot_be_cut_falls_back_to_its_circle_and_says_so(tmp_path):
    from gcs_planner.corpus import random_polygon_field

    (tmp_path / "m.toml").write_text(random_polygon_field(26).toml)  # a 30 m hedge near a notch
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stages = Stages(load_mission(tmp_path / "m.toml"))
    route, cov = stages.sprayed(stages.route())
    assert route.circled == ("hedge1",)
    assert_path_clears_zones(route.sampled(0.02)[0], stages.problem.zones)
    warning = stages.areas(route, cov).warning
    assert warning is not None and "left unsprayed" in warning
