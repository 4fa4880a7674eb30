"""Section control's runs of steps, found from the weighed steps alone, are the dense mask's runs."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.core.spray import _runs_at, _true_runs


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("elsewhere", [True, False])
def test_runs_from_the_weighed_steps_are_the_masks_runs(seed, elsewhere):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    idx = np.flatnonzero(rng.random(n) < rng.choice([0.0, 0.05, 0.5, 1.0]))
    at_idx = rng.random(len(idx)) < 0.5
    mask = np.full(n, elsewhere)
    mask[idx] = at_idx
    for got, want in zip(_runs_at(n, idx, at_idx, elsewhere), _true_runs(mask)):
        assert got.tolist() == want.tolist()
