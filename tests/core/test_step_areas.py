"""The closed-form step areas of section spray control against the overlay of each step's exact swath."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from gcs_planner.core.coverage import footprint, footprints
from gcs_planner.core.segments import Arc, Line, split_segment, swath_bounds, swath_box
from gcs_planner.core.step_areas import annulus_areas, ring_edges, strip_areas, swath_step_areas


def _geometry(rng: np.random.Generator) -> shapely.Geometry:
    """A random convex field 40 m across less eight round holes (some cut the boundary)."""
    field = Polygon(rng.uniform(0.0, 40.0, (8, 2))).convex_hull
    holes = [Point(rng.uniform(0.0, 40.0, 2)).buffer(rng.uniform(0.5, 4.0), quad_segs=8) for _ in range(8)]
    return field.difference(shapely.union_all(holes))


def _piece(seg, a: float, b: float):
    """``seg`` between its distances a and b."""
    if b < seg.length_m - 1e-12:
        seg = split_segment(seg, b)[0]
    if a > 1e-12:
        seg = split_segment(seg, a)[1]
    return seg


def _overlay(geom, seg, a, b, r_p) -> np.ndarray:
    """The reference: each stretch's swath built as a polygon (coverage.footprint), intersected."""
    return np.array([shapely.intersection(geom, footprint(_piece(seg, x, y), r_p)).area for x, y in zip(a, b)])


def _stretches(rng, length_m: float, step_m: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    cuts = np.linspace(0.0, length_m, max(2, int(length_m / step_m)) + 1)
    keep = rng.random(len(cuts) - 1) < 0.7  # not every step: the edge steps are a subset
    return cuts[:-1][keep], cuts[1:][keep]


@pytest.mark.parametrize("seed", range(6))
def test_strip_areas_equal_the_overlay_of_each_slab(seed):
    rng = np.random.default_rng(seed)
    geom = _geometry(rng)
    h = rng.uniform(-math.pi, math.pi)
    u = np.array([math.cos(h), math.sin(h)])
    start = np.array([20.0, 20.0]) - 25.0 * u
    line = Line(tuple(start), tuple(start + 50.0 * u))
    r_p = rng.uniform(1.0, 4.0)
    a, b = _stretches(rng, line.length_m)
    got = strip_areas(ring_edges(geom), start, u, r_p, a, b)
    assert got == pytest.approx(_overlay(geom, line, a, b, r_p), abs=1e-9)


@pytest.mark.parametrize("seed", range(12))
def test_annulus_areas_equal_the_overlay_of_each_sector(seed):
    """Left and right turns, sweeps up to nearly a full turn, R = r_p (the sector reaches the
    centre) and R > r_p, centres inside, outside and on the field's boundary."""
    rng = np.random.default_rng(100 + seed)
    geom = _geometry(rng)
    field = max(shapely.get_parts(geom), key=lambda p: p.area)
    r_p = rng.uniform(1.0, 3.0)
    radius = r_p if seed % 3 == 0 else r_p * rng.uniform(1.0, 3.0)
    centre = tuple(rng.uniform(5.0, 35.0, 2))
    if seed % 4 == 1:
        centre = field.exterior.interpolate(rng.uniform(0.0, field.exterior.length)).coords[0]
    sweep = rng.uniform(0.3, 2 * math.pi - 0.1) * (1 if seed % 2 else -1)
    arc = Arc(centre, radius, rng.uniform(-math.pi, math.pi), sweep)
    a, b = _stretches(rng, arc.length_m)
    edges = ring_edges(geom)
    got = annulus_areas(edges, np.zeros(len(edges), int), [arc], np.zeros(1, int), r_p, np.zeros(len(a), int), a, b)
    # footprint() draws the circles as chords 0.005 rad apart: a few micrometres squared short
    assert got == pytest.approx(_overlay(geom, arc, a, b, r_p), abs=2e-5)


@pytest.mark.parametrize("seed", range(6))
def test_swath_step_areas_across_joints_and_consecutive_arcs(seed):
    """A detour-shaped path (line, three arcs, line): steps cut at every joint, the arcs of one
    detour weighed together, against the sum of the overlays of each step's pieces."""
    rng = np.random.default_rng(200 + seed)
    geom = _geometry(rng)
    r_p = rng.uniform(1.0, 2.5)
    radius = [r_p * rng.uniform(1.0, 2.0) for _ in range(3)]
    first = Line((20.0, 0.0), (20.0, 12.0))
    a1 = Arc((20.0 + radius[0], 12.0), radius[0], math.pi, -rng.uniform(0.4, 1.2))
    a2 = Arc(
        (a1.end[0] - radius[1] * math.cos(a1.end_angle_rad), a1.end[1] - radius[1] * math.sin(a1.end_angle_rad)),
        radius[1],
        a1.end_angle_rad,
        rng.uniform(1.0, 2.5),
    )
    a3 = Arc(
        (a2.end[0] + radius[2] * math.cos(a2.end_angle_rad), a2.end[1] + radius[2] * math.sin(a2.end_angle_rad)),
        radius[2],
        a2.end_angle_rad + math.pi,
        -rng.uniform(0.4, 1.2),
    )
    h = a3.end_heading_rad
    last = Line(a3.end, (a3.end[0] + 8.0 * math.cos(h), a3.end[1] + 8.0 * math.sin(h)))
    segs = [first, a1, a2, a3, last]
    total = sum(s.length_m for s in segs)
    lo, hi = _stretches(rng, total)
    got = swath_step_areas(segs, lo, hi, [geom, geom.buffer(-0.5)], r_p)
    starts = np.cumsum([0.0] + [s.length_m for s in segs])
    for g, reference in enumerate([geom, geom.buffer(-0.5)]):
        want = np.zeros(len(lo))
        for i, (x, y) in enumerate(zip(lo, hi)):
            for k, seg in enumerate(segs):
                p, q = max(x, starts[k]) - starts[k], min(y, starts[k + 1]) - starts[k]
                if q > p:
                    want[i] += _overlay(reference, seg, [p], [q], r_p)[0]
        assert got[g] == pytest.approx(want, abs=2e-5)


def test_footprints_in_bulk_are_footprint_to_the_bit():
    """coverage.footprints builds the arcs' annular sectors in bulk: the same vertices as footprint."""
    rng = np.random.default_rng(7)
    r_p = 2.0
    arcs = [
        Arc(tuple(rng.uniform(0.0, 50.0, 2)), float(rng.choice([r_p, rng.uniform(r_p, 10.0)])), *rng.uniform(-6, 6, 2))
        for _ in range(200)
    ]
    segs = [*arcs, Line((0.0, 0.0), (3.0, 4.0)), Arc((1.0, 1.0), 1.5, 0.0, 1.0)]  # a line, a tight arc
    assert sum(a.radius_m == r_p for a in arcs) > 20
    for got, seg in zip(footprints(segs, r_p), segs):
        assert np.array_equal(shapely.get_coordinates(got), shapely.get_coordinates(footprint(seg, r_p)))


def test_swath_boxes_hold_the_swaths_and_little_more():
    """The boxes a piece's geometry is cut to hold its swath and are that swath's own box (seeded
    lines, and arcs of every sweep both ways round, some ending on an axis); round an arc tighter
    than the half width, its outer circle (a boom swept along its chords stays inside)."""
    rng = np.random.default_rng(11)
    r_p = 2.0
    segs = []
    for _ in range(400):
        start = float(rng.choice([0.0, math.pi / 2, -math.pi, rng.uniform(-math.pi, math.pi)]))
        sweep = float(rng.choice([-1.0, 1.0]) * rng.choice([math.pi / 2, rng.uniform(0.01, 2 * math.pi)]))
        centre = (float(rng.uniform(-50, 50)), float(rng.uniform(-50, 50)))
        radius = float(rng.choice([rng.uniform(0.2, r_p), rng.uniform(r_p, 12.0)]))
        segs += [Arc(centre, radius, start, sweep), Line(centre, (float(rng.uniform(-50, 50)), 7.0))]
    boxes = np.array([swath_box(seg, r_p) for seg in segs])
    swaths = [footprint(seg, r_p) for seg in segs]
    assert shapely.covers(shapely.box(*boxes.T), swaths).all()
    tight = 0
    for seg, box, swath in zip(segs, boxes, swaths):
        if isinstance(seg, Arc) and seg.radius_m < r_p:
            assert box == pytest.approx(Point(seg.center).buffer(seg.radius_m + r_p).bounds, abs=1e-6)
            tight += 1
        elif isinstance(seg, Arc):  # within the polygon's chords of the circle
            assert box == pytest.approx(swath.bounds, abs=1e-3)
        else:
            grown = (*np.minimum(seg.start, seg.end) - r_p, *np.maximum(seg.start, seg.end) + r_p)
            assert box == pytest.approx(grown, abs=1e-9)
    assert tight > 50
    assert swath_bounds(segs, r_p) == pytest.approx((*boxes[:, :2].min(axis=0), *boxes[:, 2:].max(axis=0)))
