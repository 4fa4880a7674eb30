"""The chain's dynamic programme against brute force, and a hedgerow far beyond brute force."""

import numpy as np
import pytest

from gcs_planner.core.chain import MAX_SKIP, ChainZone, brute_force_front, pareto_front
from gcs_planner.core.cluster import Blocker
from gcs_planner.core.segments import area_between_path_and_axis, path_length
from tests.checkers import assert_tangent_continuous, assert_turn_radius


def _accept(zones):
    def accept(pieces):
        return all(
            min(p.distance_to((z.blocker.s_m, z.blocker.t_m)) for p in pieces) >= z.blocker.radius_m - 1e-9
            for z in zones
        )

    return accept


def _row(rng, n):
    s, zones = 0.0, []
    for _ in range(n):
        s += float(rng.uniform(2.5, 7.0))
        one_side = rng.random() < 0.2
        sides = ((1,) if rng.random() < 0.5 else (-1,)) if one_side else (1, -1)
        zones.append(ChainZone(Blocker(s, float(rng.uniform(-1.5, 1.5)), float(rng.uniform(0.4, 3.0))), sides))
    return zones


def _key(front):
    return sorted((round(c.extra_length_m, 7), round(c.area_m2, 7)) for c in front)


@pytest.mark.parametrize("seed", range(60))
def test_front_equals_brute_force_and_measures_are_exact(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7)) if seed < 55 else 8  # brute force is 3^n
    rz = float(rng.uniform(1.0, 4.0))
    zones = _row(rng, n)
    dp = pareto_front(zones, rz, _accept(zones))
    assert _key(dp) == _key(brute_force_front(zones, rz, _accept(zones)))
    for c in dp:
        segs = list(c.segments)
        assert segs[0].start[1] == pytest.approx(0.0, abs=1e-9) and segs[-1].end[1] == pytest.approx(0.0, abs=1e-9)
        assert path_length(segs) - (segs[-1].end[0] - segs[0].start[0]) == pytest.approx(c.extra_length_m, abs=1e-7)
        assert area_between_path_and_axis(segs) == pytest.approx(c.area_m2, abs=1e-7)
        assert_tangent_continuous(segs, tol_rad=1e-6, tol_m=1e-6)
        assert_turn_radius(segs, min(rz, min(z.blocker.radius_m for z in zones)))
        for z, side in zip(zones, c.sides):
            assert side == 0 or side in z.sides
        # never more than MAX_SKIP zones in a row left out
        run = 0
        for side in c.sides:
            run = run + 1 if side == 0 else 0
            assert run <= MAX_SKIP


def test_a_sixty_tree_hedgerow_along_the_pass_has_a_front():
    zones = [ChainZone(Blocker(4.0 * i, 0.3 * (-1) ** i, 1.0)) for i in range(60)]
    front = pareto_front(zones, 2.0, _accept(zones))
    assert front
    for c in front:
        for z in zones:
            b = z.blocker
            assert min(p.distance_to((b.s_m, b.t_m)) for p in c.segments) >= b.radius_m - 1e-9
        # the detour covers the whole row: it leaves the pass before the first tree and rejoins after the last
        assert c.segments[0].start[0] <= -1.0 and c.segments[-1].end[0] >= 4.0 * 59 + 1.0


@pytest.mark.parametrize("start", [0, 20, 50])
def test_hedgerow_sub_chains_equal_brute_force(start):
    """missions/hedgerow.toml's row (0.6 m trees 4 m apart, +-0.3 m off the pass, safety 0.3, margins
    0.5 + 0.1): any 7 consecutive trees give the brute-force front."""
    r = 0.6 + 0.3 + 0.5 + 0.1
    zones = [ChainZone(Blocker(4.0 * i, -0.3 if i % 2 == 0 else 0.3, r)) for i in range(start, start + 7)]
    assert _key(pareto_front(zones, 2.0, _accept(zones))) == _key(brute_force_front(zones, 2.0, _accept(zones)))
