"""The paper's Section 4 numbers, and the planner on other fields."""

import itertools
import math

import pytest
from shapely.geometry import Polygon

from gcs_planner.core.obstacles import Zone
from gcs_planner.core.planner import Problem, plan
from gcs_planner.core.search import Option, exhaustive_sides
from gcs_planner.core.segments import path_length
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


@pytest.mark.parametrize("name", ["paper_sec4", "l_shaped", "rotated_quad"])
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


def test_detour_into_a_neighbouring_zone_takes_the_other_side():
    # a zone on pass x = 2 whose opposite-side detour would hit a zone just west of the pass
    zones = (Zone("A", (3.0, 15.0), 2.0), Zone("B", (0.2, 15.0), 1.0))
    problem = Problem(Polygon([(-4, 0), (20, 0), (20, 30), (-4, 30)]), math.pi / 2, 2.0, 2.0, zones, 4.0)
    p = plan(problem, "improved")
    a = next(d for d in p.detours if d.zone_name == "A")
    assert a.relation == "same", "the short (opposite) side is blocked by B"
    assert "B" not in p.avoided, "B touches no pass; it only blocks a detour"
    assert_path_clears_zones(p.path_xy(), zones)


def test_obstacle_that_fits_on_neither_side_is_a_clear_error():
    zones = (Zone("silo", (10.0, 15.0), 11.0),)
    problem = Problem(Polygon([(0, 0), (20, 0), (20, 30), (0, 30)]), math.pi / 2, 2.0, 2.0, zones, 1.0)
    with pytest.raises(PlanningError, match="silo.*pass") as info:
        plan(problem, "improved")
    assert info.value.obstacles == ("silo",)


def test_search_equals_brute_force_on_random_options():
    import random

    rng = random.Random(7)
    objective = lambda dl, ds: 0.3 * math.atan(150 + dl) + 0.7 * math.atan(ds / 10)  # noqa: E731
    for _ in range(200):
        n = rng.randint(1, 8)
        opts = [[Option(rng.uniform(0, 5), rng.uniform(0, 30)) for _ in range(rng.choice([1, 2]))] for _ in range(n)]
        best = exhaustive_sides(opts, objective)
        brute = min(
            itertools.product(*[range(len(o)) for o in opts]),
            key=lambda c: objective(
                sum(opts[i][k].extra_length_m for i, k in enumerate(c)),
                sum(opts[i][k].area_m2 for i, k in enumerate(c)),
            ),
        )
        value = objective(
            sum(opts[i][k].extra_length_m for i, k in enumerate(brute)),
            sum(opts[i][k].area_m2 for i, k in enumerate(brute)),
        )
        assert best.objective == pytest.approx(value, abs=1e-12)
        assert objective(best.extra_length_m, best.area_m2) == pytest.approx(best.objective)
