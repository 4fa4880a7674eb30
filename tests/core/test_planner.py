"""The paper's Section 4 numbers, and the planner on other fields."""

import math

import pytest
from shapely.geometry import Polygon

from gcs_planner.core.detours import improved_detour
from gcs_planner.core.obstacles import Zone
from gcs_planner.core.planner import Problem, plan
from gcs_planner.core.segments import path_length, sample_path
from gcs_planner.errors import PlanningError
from gcs_planner.spec import load_mission
from tests.checkers import assert_inside, assert_path_clears_zones, assert_tangent_continuous, assert_turn_radius
from tests.conftest import MISSIONS


def test_paper_improved_reproduces_section_4_1(paper_spec):
    p = plan(paper_spec.problem(), "improved")
    assert p.path_length_m == pytest.approx(152.79, abs=0.01)
    assert p.overlap_skip_area_m2 == pytest.approx(17.02, abs=0.01)
    assert p.baseline_length_m == pytest.approx(150.0)
    assert round(p.length_increase_pct, 1) == 1.9
    assert p.avoided == ("D1", "D3", "D4") and "D2" not in p.avoided
    assert p.small == ("D3",)
    by_name = {d.zone_name: d for d in p.detours}
    assert by_name["D1"].pass_index == 0 and by_name["D3"].pass_index == 3 and by_name["D4"].pass_index == 3
    for name in ("D1", "D4"):
        assert by_name[name].relation == "opposite"
    assert by_name["D1"].extra_length_m == pytest.approx(0.4904, abs=1e-4)
    assert by_name["D3"].area_m2 == pytest.approx(2.6458, abs=1e-4)
    assert by_name["D4"].area_m2 == pytest.approx(11.7312, abs=1e-4)


def test_paper_traditional_matches_section_4_2(paper_spec):
    p = plan(paper_spec.problem(), "traditional")
    assert p.path_length_m == pytest.approx(150.56, abs=0.1)
    assert p.overlap_skip_area_m2 == pytest.approx(51.94, rel=0.05)


def test_lengths_and_areas_agree_with_the_constructed_paths(paper_spec):
    p = plan(paper_spec.problem(), "improved")
    for d in p.detours:
        assert d.geometric_extra_length_m == pytest.approx(d.extra_length_m, abs=1e-6)
        assert d.geometric_area_m2 == pytest.approx(d.area_m2, abs=1e-6)
    assert sum(path_length(pp.segments) for pp in p.passes) == pytest.approx(
        p.baseline_length_m + sum(d.extra_length_m for d in p.detours), abs=1e-6
    )


@pytest.mark.parametrize("name", sorted(p.stem for p in MISSIONS.glob("*.toml")))
@pytest.mark.parametrize("method", ["improved", "traditional"])
def test_every_mission_plans_safely(name, method):
    spec = load_mission(MISSIONS / f"{name}.toml")
    problem = spec.problem()
    p = plan(problem, method)
    assert p.avoided, "each example has obstacles in the way"
    xy = p.path_xy(0.05)
    assert_path_clears_zones(xy, problem.zones)
    assert_inside(xy, problem.flight_area)
    for pp in p.passes:
        assert_tangent_continuous(pp.segments)
        assert_turn_radius(pp.segments, problem.turn_radius_m)
        assert math.dist(pp.segments[0].start, pp.pass_.start) < 1e-9
        assert math.dist(pp.segments[-1].end, pp.pass_.end) < 1e-9
    if method == "improved":
        assert p.overlap_skip_area_m2 < plan(problem, "traditional").overlap_skip_area_m2


def test_zone_beside_the_pass_is_taken_into_the_detour():
    # A blocks pass x = 2 (flown southwards, so west is its right); its short detour (west, to
    # x = 1) would enter B, which touches no pass: the detour must go round B as well, or east.
    zones = (Zone("A", (3.0, 15.0), 2.0), Zone("B", (0.2, 15.0), 1.0))
    problem = Problem(Polygon([(-4, 0), (20, 0), (20, 30), (-4, 30)]), math.pi / 2, 2.0, 2.0, zones, 4.0)
    # pass frame heading south: s = 30 - y, t (to the left, east) = x - 2; A at s = 15, t = +1
    plain = improved_detour(15.0, 1.0, 2.0, -1, 2.0)  # A's opposite-side detour on its own
    xy = [(2.0 + t, 30.0 - s) for s, t in sample_path(plain.segments, 0.01)]
    assert min(math.dist(q, (0.2, 15.0)) for q in xy) < 1.0, "the plain detour would enter B"
    p = plan(problem, "improved")
    assert "B" not in p.avoided, "B touches no pass; it only blocks a detour"
    (a,) = p.detours
    assert a.zone_name == "A" and a.side == "right" and a.relation == "clustered"
    assert_path_clears_zones(p.path_xy(), zones)
    # going round both to the west beats A's same-side (east) detour: dL 2.7990, S 11.6190
    assert p.overlap_skip_area_m2 < 11.6190 and p.path_length_m - p.baseline_length_m < 2.7990


def test_obstacle_that_fits_on_neither_side_is_a_clear_error():
    zones = (Zone("silo", (10.0, 15.0), 11.0),)
    problem = Problem(Polygon([(0, 0), (20, 0), (20, 30), (0, 30)]), math.pi / 2, 2.0, 2.0, zones, 1.0)
    with pytest.raises(PlanningError, match="silo.*pass") as info:
        plan(problem, "improved")
    assert info.value.obstacles == ("silo",)
