import math

import pytest
from shapely.geometry import Point, Polygon

from gcs_planner.core.passes import MIN_LAST_GAP_FRACTION, boustrophedon, generate_passes


def test_paper_field_gives_five_boustrophedon_passes():
    passes = boustrophedon(generate_passes(Polygon([(0, 0), (20, 0), (20, 30), (0, 30)]), math.pi / 2, 4.0))
    assert [p.start[0] for p in passes] == [2, 6, 10, 14, 18]
    assert [p.start[1] for p in passes] == [0, 30, 0, 30, 0]
    assert [p.end[1] for p in passes] == [30, 0, 30, 0, 30]
    assert sum(p.length_m for p in passes) == pytest.approx(150.0)


def test_width_not_a_whole_number_of_swaths_leaves_no_strip():
    passes = generate_passes(Polygon([(0, 0), (21, 0), (21, 10), (0, 10)]), math.pi / 2, 4.0)
    xs = [p.start[0] for p in passes]
    assert xs[0] == pytest.approx(2.0) and xs[-1] == pytest.approx(19.0)
    # every point across the field is within one swath half-width of a pass
    assert max(b - a for a, b in zip([0.0] + xs, xs + [21.0])) <= 4.0 + 1e-9


def test_non_convex_field_splits_lines_into_passes():
    # a U shape, passes along +x: the lines across both arms (y > 10) are cut in two
    u = Polygon([(0, 0), (30, 0), (30, 30), (20, 30), (20, 10), (10, 10), (10, 30), (0, 30)])
    passes = boustrophedon(generate_passes(u, 0.0, 4.0))
    lines = sorted({p.line_index for p in passes})
    pieces = {line: [p for p in passes if p.line_index == line] for line in lines}
    for ps in pieces.values():
        y = ps[0].start[1]
        assert len(ps) == (2 if y > 10 else 1), f"line at y={y}"
        assert len({round(p.direction[0]) for p in ps}) == 1, "pieces of one line are flown in one direction"
    for p in passes:
        mid = Point((p.start[0] + p.end[0]) / 2, (p.start[1] + p.end[1]) / 2)
        assert u.contains(mid)
        assert p.length_m == pytest.approx(10.0 if p.start[1] > 10 else 30.0)


def test_rotated_passes_are_parallel_and_spaced():
    field = Polygon([(0, 0), (70, 20), (55, 75), (-10, 50)])
    a = math.radians(30)
    passes = generate_passes(field, a, 6.0)
    for p in passes:
        ux, uy = p.direction
        assert abs(abs(ux * math.cos(a) + uy * math.sin(a)) - 1.0) < 1e-9
    offsets = sorted({round(-p.start[0] * math.sin(a) + p.start[1] * math.cos(a), 6) for p in passes})
    gaps = [b - a for a, b in zip(offsets, offsets[1:])]
    assert all(g <= 6.0 + 1e-6 for g in gaps) and gaps.count(pytest.approx(6.0)) >= len(gaps) - 1


def test_a_hair_over_whole_swaths_adds_no_pass_next_to_its_neighbour():
    # 12.01 m strip, 6 m swath: two passes, centred; not a third one 1 cm from the second
    passes = generate_passes(Polygon([(0, 0), (12.01, 0), (12.01, 100), (0, 100)]), math.pi / 2, 6.0)
    assert [p.start[0] for p in passes] == [pytest.approx(3.005), pytest.approx(9.005)]


def test_a_real_leftover_strip_still_gets_its_overlapping_pass():
    passes = generate_passes(Polygon([(0, 0), (13, 0), (13, 100), (0, 100)]), math.pi / 2, 6.0)
    xs = [p.start[0] for p in passes]
    assert xs == [pytest.approx(3.0), pytest.approx(9.0), pytest.approx(10.0)]
    gaps = [b - a for a, b in zip(xs, xs[1:])]
    assert min(gaps) >= MIN_LAST_GAP_FRACTION * 6.0
