"""pass_angle_deg = "auto": the bulk estimate, the polder, and 20 seeded random fields."""

import doctest
import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from gcs_planner.core import pass_angle
from gcs_planner.core.pass_angle import choose_pass_angle, estimate_angle, turn_time_s
from gcs_planner.core.passes import generate_passes
from gcs_planner.core.planner import pass_lines
from gcs_planner.core.route import plan_route
from gcs_planner.core.vehicle import VehicleLimits
from gcs_planner.corpus import random_field
from gcs_planner.spec import load_mission
from gcs_planner.spec.parse import parse_mission
from tests.conftest import MISSIONS

LIMITS = VehicleLimits.from_cruise(5.0, 3.0)


def test_docstring_examples():
    assert doctest.testmod(pass_angle).failed == 0


def test_the_estimate_counts_the_passes_generate_passes_draws():
    l_shape = Polygon([(0, 0), (80, 0), (80, 30), (30, 30), (30, 70), (0, 70)])
    for angle in (0.0, 17.0, 45.0, 90.0, 133.0):
        est = estimate_angle(l_shape, angle, 6.0, 6.0, 3.0, LIMITS)
        drawn = generate_passes(l_shape, math.radians(angle), 6.0)
        assert est.passes == len(drawn)
        assert est.pass_length_m == pytest.approx(sum(p.length_m for p in drawn), rel=1e-9)
        assert est.turns == len(drawn) - 1


def test_the_turn_time_is_the_faster_of_bulb_and_slowed_semicircle():
    wide = turn_time_s(LIMITS, 10.0)  # lines 2 r_z + 4 m apart: arc, straight, arc at cruise
    assert wide == pytest.approx((math.pi * 3.0 + 4.0) / 5.0)
    close = turn_time_s(LIMITS, 2.0)  # closer than 2 r_z: slower semicircle or a bulb, whichever is faster
    assert 0.0 < close < wide * 3.0


def test_a_long_strip_is_flown_along_its_length():
    c = choose_pass_angle(box(0, 0, 40, 400), 6.0, 6.0, 3.0, LIMITS)
    assert c.angle_deg == 90.0 and c.chosen == c.default  # the default wins its tie with the edge direction
    c = choose_pass_angle(box(0, 0, 400, 40), 6.0, 6.0, 3.0, LIMITS)
    assert c.angle_deg == 0.0 and c.chosen.passes == 7 and c.default.passes == 67


def test_polder_auto_needs_at_least_a_fifth_fewer_passes_than_the_default():
    spec = load_mission(MISSIONS / "polder.toml")
    assert spec.field.pass_angle_deg == "auto"
    auto = spec.problem()
    default = replace(spec, field=replace(spec.field, pass_angle_deg=90.0)).problem()
    assert auto.angle_choice is not None and default.angle_choice is None
    n_auto, n_default = len(pass_lines(auto)), len(pass_lines(default))
    assert n_auto <= 0.8 * n_default, (n_auto, n_default)  # 90 vs 129
    assert auto.angle_choice.chosen.passes == n_auto and auto.angle_choice.default.passes == n_default
    assert auto.angle_choice.chosen.time_s < auto.angle_choice.default.time_s


def _random_problem(seed: int):
    kind = ("rectangle", "skewed", "l_shape", "u_shape")[seed % 4]
    spec = parse_mission(tomllib.loads(random_field(seed, kind).toml))
    spec = replace(spec, obstacles=(), field=replace(spec.field, pass_angle_deg="auto"))
    return spec.problem(), spec.vehicle.limits()


@pytest.mark.parametrize("seed", range(20))
def test_auto_is_never_worse_than_0_90_or_the_longest_edge(seed):
    problem, limits = _random_problem(seed)
    choice = problem.angle_choice
    coords = np.asarray(problem.field.exterior.coords)
    d = np.diff(coords, axis=0)
    k = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
    longest = math.degrees(math.atan2(d[k, 1], d[k, 0]))
    swath, spacing = 2.0 * problem.spray_radius_m, problem.pass_spacing_m
    for ref in (0.0, 90.0, longest):
        est = estimate_angle(problem.field, ref, swath, spacing, problem.spray_radius_m, limits)
        assert choice.chosen.time_s <= est.time_s + 1e-9, (ref, est, choice.chosen)
        drawn = pass_lines(replace(problem, pass_angle_rad=math.radians(ref)))
        assert est.passes == len(drawn)


@pytest.mark.parametrize("seed", [1, 9, 13])
def test_the_planned_route_at_the_auto_angle_is_faster_than_the_default(seed):
    """The estimate ranks angles as the planner flies them (fields where auto leaves 90 degrees)."""
    problem, limits = _random_problem(seed)
    assert abs(problem.angle_choice.angle_deg - 90.0) > 1.0
    auto = plan_route(problem, limits).flight_time_s
    default = plan_route(replace(problem, pass_angle_rad=math.pi / 2), limits).flight_time_s
    assert auto < default
