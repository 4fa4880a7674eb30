"""The safety corpus of polygon obstacles and holes: buildings, L-shaped buildings, ditches and
hedges (lines with a width), ponds, polygon holes, with trees, on rectangles, skewed and L-shaped
fields at any pass angle. Each is planned safely (route and mission legs out of every outline and
circle, the validator satisfied) or refused with one line. ``bench/safety.py --polygons`` runs
hundreds; here a fixed slice of the same seeds."""

import pytest

from gcs_planner.corpus import SHAPES, random_polygon_field
from gcs_planner.safety_check import check_polygon_field
from tests.checkers import assert_planned_safely_or_refused_cleanly

SEEDS = range(16)  # ~12 s of CPU; the suite stays under 90 s


@pytest.mark.parametrize("seed", SEEDS)
def test_polygon_field_is_planned_safely_or_refused_cleanly(seed):
    assert_planned_safely_or_refused_cleanly(check_polygon_field(seed))


def test_the_polygon_corpus_covers_every_shape():
    fields = [random_polygon_field(s) for s in SEEDS]
    seen = {name for f in fields for name in f.layout.split("+")}
    assert set(SHAPES) <= seen
    assert any(f.side_files for f in fields), "holes come as a GeoJSON field"
