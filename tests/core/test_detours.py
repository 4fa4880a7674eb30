"""The improved detour against the paper-notes test vectors and its own closed forms."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.core.detours import improved_detour
from gcs_planner.core.segments import area_between_path_and_axis, path_length, sample_path
from tests.checkers import assert_tangent_continuous, assert_turn_radius

# (l, r, side relative to the centre, dL, S, max lateral excursion), r_z = 2: ../shared/docs/paper-notes.md
VECTORS = [
    (1.0, 2.0, "opposite", 0.4904, 2.6458, 1.0),
    (1.0, 2.0, "same", 2.7990, 11.6190, 3.0),
    (0.5, 3.0, "opposite", 1.8117, 11.7312, 2.5),
    (0.5, 3.0, "same", 3.1216, 18.2548, 3.5),
    (0.0, 3.0, "opposite", 2.4276, 14.9615, 3.0),
    (2.0, 4.0, "opposite", 1.1486, 10.0928, 2.0),
    (2.0, 4.0, "same", 6.8496, 42.8496, 6.0),
    (0.0, 1.0, "opposite", 0.4904, 2.6458, 1.0),  # D3, small-obstacle model
]


@pytest.mark.parametrize("centre_side", [1, -1])
@pytest.mark.parametrize(("l", "r", "relation", "dl", "s", "excursion"), VECTORS)
def test_paper_notes_vectors(l, r, relation, dl, s, excursion, centre_side):
    t = centre_side * l
    side = -centre_side if relation == "opposite" else centre_side
    d = improved_detour(10.0, t, r, side, 2.0)
    assert d.extra_length_m == pytest.approx(dl, abs=1e-4)
    assert d.area_m2 == pytest.approx(s, abs=1e-4)
    assert d.excursion_m == pytest.approx(excursion, abs=1e-9)
    pts = sample_path(d.segments, 0.001)
    assert abs(pts[:, 1]).max() == pytest.approx(excursion, abs=1e-3)  # samples within 1 mm of the arcs
    assert (pts[:, 1] * side).min() >= -1e-12, "the detour stays on its side of the pass"


def test_d1_opposite_area_is_sqrt7():
    d = improved_detour(10.0, -1.0, 2.0, 1, 2.0)
    assert d.area_m2 == pytest.approx(7**0.5, abs=1e-12)


@settings(max_examples=400, deadline=None)
@given(
    st.floats(0.3, 8.0),  # r
    st.floats(0.0, 0.999),  # l / r
    st.sampled_from([1, -1]),  # centre side
    st.sampled_from([1, -1]),  # detour side
    st.floats(0.5, 6.0),  # r_z
)
def test_closed_forms_equal_the_constructed_geometry(r, frac, centre_side, side, rz):
    t = centre_side * frac * r
    d = improved_detour(5.0, t, r, side, rz)
    segs = d.segments
    assert path_length(segs) - (d.s_to_m - d.s_from_m) == pytest.approx(d.extra_length_m, abs=1e-6)
    assert area_between_path_and_axis(segs) == pytest.approx(d.area_m2, abs=1e-6)
    assert segs[0].start == pytest.approx((d.s_from_m, 0.0), abs=1e-9)
    assert segs[-1].end == pytest.approx((d.s_to_m, 0.0), abs=1e-9)
    assert abs(segs[0].start_heading_rad) < 1e-9 and abs(segs[-1].end_heading_rad) < 1e-9
    assert_tangent_continuous(segs)
    assert_turn_radius(segs, rz)
    # clears the zone (touches it), and the pass line is left and rejoined on the chosen side
    pts = sample_path(segs, 0.001)
    dist = ((pts[:, 0] - 5.0) ** 2 + (pts[:, 1] - t) ** 2) ** 0.5
    assert dist.min() >= r - 1e-6


def test_crossing_is_required():
    with pytest.raises(ValueError, match="does not cross"):
        improved_detour(0.0, 2.0, 2.0, 1, 2.0)
