"""Seeded random planning problems for tests and benchmarks (rectangular fields, clustered obstacles)."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

from .objective import Objective
from .obstacles import Zone
from .planner import Problem

__all__ = ["random_problem"]


def random_problem(
    rng: np.random.Generator,
    *,
    width_m: float,
    length_m: float,
    obstacles: int,
    radius_m: tuple[float, float] = (0.5, 6.0),
    spray_radius_m: float = 2.0,
    turn_radius_m: float = 2.0,
    clustered: float = 0.5,
    objective: Objective | None = None,
) -> Problem:
    """A ``width_m`` x ``length_m`` field (passes along +y) with ``obstacles`` zones.

    A fraction ``clustered`` of the zones is placed next to an earlier zone along the same pass
    line, so that their detours interact; the rest are uniform over the field, away from its ends.
    """
    zones: list[Zone] = []
    lo, hi = radius_m
    swath = 2.0 * spray_radius_m
    lines = max(1, int(width_m // swath))
    for i in range(obstacles):
        r = float(rng.uniform(lo, hi))
        if zones and rng.random() < clustered:
            base = zones[int(rng.integers(len(zones)))]
            gap = float(rng.uniform(0.5, 2.5)) * (r + base.radius_m)
            x = base.center[0] + float(rng.uniform(-0.8, 0.8)) * spray_radius_m
            y = base.center[1] + gap * (1 if rng.random() < 0.5 else -1)
        else:
            x = spray_radius_m + swath * int(rng.integers(lines)) + float(rng.uniform(-0.9, 0.9)) * spray_radius_m
            y = float(rng.uniform(0.0, length_m))
        margin_y = r + 3.0 * turn_radius_m + hi
        y = min(max(y, margin_y), length_m - margin_y)
        zones.append(Zone(f"O{i + 1}", (min(max(x, 0.0), width_m), y), r))
    field = Polygon([(0, 0), (width_m, 0), (width_m, length_m), (0, length_m)])
    return Problem(
        field,
        math.pi / 2,
        spray_radius_m,
        turn_radius_m,
        tuple(zones),
        2.0 * turn_radius_m,
        objective or Objective(),
    )
