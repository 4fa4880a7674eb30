"""Segments in bulk: the array forms against the segments' own methods."""

import numpy as np
import pytest

from gcs_planner.core.segments import Arc, Line, distances, line_distances


def _arcs(rng, n):
    return [(rng.uniform(-5, 5, 2), rng.uniform(0.5, 5), rng.uniform(-6, 6, 2)) for _ in range(n)]


def test_distances_are_each_segments_own_distance():
    rng = np.random.default_rng(21)
    segs = [
        Line((1.0, 1.0), (1.0, 1.0)),  # no length
        *(Line(tuple(rng.uniform(-10, 10, 2)), tuple(rng.uniform(-10, 10, 2))) for _ in range(6)),
        *(
            Arc(tuple(rng.uniform(-5, 5, 2)), float(rng.uniform(0.5, 5)), *map(float, rng.uniform(-6, 6, 2)))
            for _ in range(6)
        ),
        Arc((0.0, 0.0), 2.0, 0.3, 0.0),  # no sweep
    ]
    pts = np.vstack([rng.uniform(-12, 12, (300, 2)), [[0.0, 0.0]]])  # and an arc's centre
    want = np.array([[s.distance_to((float(x), float(y))) for s in segs] for x, y in pts])
    assert distances(segs, pts) == pytest.approx(want, abs=1e-12)
    lines = [s for s in segs if isinstance(s, Line)]
    got = line_distances(np.array([(*s.start, *s.end) for s in lines]), pts)
    assert got == pytest.approx(want[:, : len(lines)], abs=1e-12)
