"""Bulk versions of per-piece checks give exactly the per-piece answers."""

import math

import numpy as np

from gcs_planner.core.clearance import ClearanceChecker
from gcs_planner.core.segments import Arc, Line
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS


def test_pieces_leaving_area_is_leaves_area_piece_by_piece():
    stages = Stages(load_mission(MISSIONS / "farmyard.toml"))
    p = stages.problem
    checker = ClearanceChecker(p.zones, p.flight_area)
    segs = [r.segment for r in stages.route().segments]
    # and pieces around the flight area's boundary, some poking out
    rng = np.random.default_rng(5)
    x0, y0, x1, y1 = p.flight_area.bounds
    for _ in range(200):
        a = (rng.uniform(x0 - 5, x1 + 5), rng.uniform(y0 - 5, y1 + 5))
        if rng.random() < 0.5:
            segs.append(Line(a, (a[0] + rng.uniform(-20, 20), a[1] + rng.uniform(-20, 20))))
        else:
            segs.append(Arc(a, rng.uniform(1.0, 10.0), rng.uniform(-math.pi, math.pi), rng.uniform(-4.0, 4.0)))
    want = [i for i, seg in enumerate(segs) if checker.leaves_area([seg])]
    assert 10 < len(want) < len(segs)
    assert checker.pieces_leaving_area(segs) == want
