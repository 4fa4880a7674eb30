"""The exact solver against brute force, and the paper's GA against the exact solver."""

import itertools
import math

import numpy as np
import pytest

from gcs_planner.core.planner import plan, side_choices
from gcs_planner.core.scenarios import random_problem
from gcs_planner.core.search import ClusterChoices, ExactSearch, GeneticSearch, Option
from gcs_planner.errors import PlanningError
from tests.checkers import assert_inside, assert_path_clears_zones


def _total(clusters, evaluate, combo):
    opts = [c.options[k] for c, k in zip(clusters, combo)]
    return float(evaluate(np.array([sum(o.extra_length_m for o in opts)]), np.array([sum(o.area_m2 for o in opts)]))[0])


def _brute_force_sides(clusters, evaluate):
    """Every combination of the clusters' options (each cluster's exact front of side choices)."""
    best = math.inf
    for combo in itertools.product(*[range(len(c.options)) for c in clusters]):
        best = min(best, _total(clusters, evaluate, combo))
    return best


def scenarios(count=40):
    """Seeded random fields with 3-8 obstacles, most of them next to another: interacting clusters."""
    found = []
    for seed in itertools.count():
        rng = np.random.default_rng(seed)
        problem = random_problem(
            rng, width_m=40, length_m=60, obstacles=int(rng.integers(3, 9)), radius_m=(0.5, 4.0), clustered=0.6
        )
        try:
            clusters, evaluate = side_choices(problem)
        except PlanningError:
            continue  # a wall of zones with no safe way past: covered by the error tests
        if sum(c.size for c in clusters) <= 12:
            found.append((seed, problem, clusters, evaluate))
        if len(found) == count:
            return found
    raise AssertionError("unreachable")


SCENARIOS = scenarios()


def test_scenarios_have_interacting_clusters():
    interacting = sum(any(c.size > 1 for c in clusters) for _, _, clusters, _ in SCENARIOS)
    assert interacting >= len(SCENARIOS) // 2, interacting


@pytest.mark.parametrize("case", range(len(SCENARIOS)))
def test_exact_equals_brute_force_over_all_side_choices(case):
    _, _, clusters, evaluate = SCENARIOS[case]
    result = ExactSearch()(clusters, evaluate)
    assert result.objective == pytest.approx(_brute_force_sides(clusters, evaluate), abs=1e-12)
    assert _total(clusters, evaluate, result.choice) == pytest.approx(result.objective, abs=1e-12)


def test_ga_with_the_paper_parameters_finds_the_optimum_on_95_percent():
    hits = 0
    for seed, _, clusters, evaluate in SCENARIOS:
        exact = ExactSearch()(clusters, evaluate)
        ga = GeneticSearch(population=100, generations=200, crossover=0.9, mutation=0.01, seed=seed)(clusters, evaluate)
        assert ga.objective >= exact.objective - 1e-12, "the GA never beats the true optimum"
        hits += ga.objective <= exact.objective + 1e-12
    assert hits >= math.ceil(0.95 * len(SCENARIOS)), f"{hits}/{len(SCENARIOS)}"


@pytest.mark.parametrize("case", range(len(SCENARIOS)))
def test_planned_paths_clear_every_zone_and_stay_in_the_flight_area(case):
    _, problem, _, _ = SCENARIOS[case]
    p = plan(problem)
    xy = p.path_xy(0.05)
    assert_path_clears_zones(xy, problem.zones)
    assert_inside(xy, problem.flight_area)


def test_exact_search_on_synthetic_fronts_equals_enumeration():
    rng = np.random.default_rng(11)
    for _ in range(200):
        clusters = []
        for _ in range(int(rng.integers(1, 7))):
            k = int(rng.integers(1, 3))
            combos = list(itertools.product((1, -1), repeat=k))
            keep = [c for c in combos if rng.random() < 0.8] or combos[:1]
            clusters.append(ClusterChoices(k, tuple(Option(c, rng.uniform(0, 5), rng.uniform(0, 30)) for c in keep)))
        w = rng.uniform(0.05, 1.0)
        evaluate = lambda dl, ds, w=w: w * np.arctan(150 + dl) + (1 - w) * np.arctan(ds / 10)  # noqa: E731
        best = min(_total(clusters, evaluate, c) for c in itertools.product(*[range(len(c.options)) for c in clusters]))
        assert ExactSearch()(clusters, evaluate).objective == pytest.approx(best, abs=1e-12)


def test_ga_is_deterministic_for_a_seed():
    _, _, clusters, evaluate = SCENARIOS[0]
    a = GeneticSearch(seed=5, generations=30)(clusters, evaluate)
    b = GeneticSearch(seed=5, generations=30)(clusters, evaluate)
    assert a == b


def test_both_searches_give_the_paper_plan(paper_spec):
    for search in (ExactSearch(), GeneticSearch()):
        p = plan(paper_spec.problem(), "improved", search)
        assert p.path_length_m == pytest.approx(152.79, abs=0.01)
        assert p.overlap_skip_area_m2 == pytest.approx(17.02, abs=0.01)
        assert p.search == search.name


def test_ga_searches_a_cluster_too_large_for_a_table_of_its_patterns():
    """A tree row is one cluster of many obstacles with a few feasible side choices: the GA keys
    its patterns (2^60 here) without a table of them all, and finds the best of its few options;
    past 62 obstacles in all it refuses with a planning error naming the search."""
    rng = np.random.default_rng(3)
    size = 60
    combos = {tuple(int(s) for s in rng.choice((1, -1), size)) for _ in range(40)}
    options = tuple(Option(c, float(rng.uniform(0, 5)), float(rng.uniform(0, 30))) for c in sorted(combos))
    clusters = [ClusterChoices(size, options), ClusterChoices(1, (Option((1,), 1.0, 2.0), Option((-1,), 0.5, 3.0)))]
    evaluate = lambda dl, ds: 0.5 * np.arctan(150 + dl) + 0.5 * np.arctan(ds / 10)  # noqa: E731
    best = min(_total(clusters, evaluate, c) for c in itertools.product(range(len(options)), range(2)))
    got = GeneticSearch(generations=60)(clusters, evaluate)
    assert got.objective == pytest.approx(best, abs=1e-12)
    too_many = [ClusterChoices(63, (Option((1,) * 63, 0.0, 0.0),))]
    with pytest.raises(PlanningError, match="genetic search"):
        GeneticSearch()(too_many, evaluate)
