"""The safety corpus: seeded random fields of every kind, planned as a user would, checked exactly.

Every field is either refused with one clean line (exit 2 from the CLI) or planned with a route
and mission legs (after densification and degE7 rounding) that keep out of every zone, stay in
the flight area and never turn tighter than the vehicle can at its speed (the validator). The
bench (``bench/safety.py``) runs thousands; here a fixed slice of the same seeds.
"""

import pytest

from gcs_planner.corpus import KINDS, random_field
from gcs_planner.safety_check import check_field
from tests.checkers import assert_planned_safely_or_refused_cleanly

SEEDS = range(100)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_field_is_planned_safely_or_refused_cleanly(seed):
    assert_planned_safely_or_refused_cleanly(check_field(seed))


def test_the_safety_check_measures_no_coverage(monkeypatch):
    """It checks the route and the mission against the zones: coverage would be work for nothing."""
    from gcs_planner import pipeline

    measured, real = [], pipeline.coverage_of
    monkeypatch.setattr(pipeline, "coverage_of", lambda *a, **k: measured.append(a) or real(*a, **k))
    assert_planned_safely_or_refused_cleanly(check_field(3))
    assert measured == []


def test_the_corpus_covers_every_kind_and_layout():
    fields = [random_field(s) for s in SEEDS]
    assert {f.kind for f in fields} == set(KINDS)
    assert {f.layout for f in fields} == {"isolated", "clusters", "tree_row"}
    assert any(f.obstacles >= 13 and f.layout == "tree_row" for f in fields)
