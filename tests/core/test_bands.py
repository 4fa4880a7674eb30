"""A path's swath as one band polygon, against GEOS's union of its pieces' footprints."""

import math

import numpy as np
import pytest
import shapely

import gcs_planner.core.bands as bands
from gcs_planner.core.bands import swath_unions
from gcs_planner.core.coverage import footprints
from gcs_planner.core.segments import Arc, Line

R_P = 2.0


def _path(rng: np.random.Generator, n: int, radii: tuple[float, ...], turn: float) -> list:
    """``n`` tangent-continuous pieces from a random pose: lines, and left and right arcs of the
    given radii (r_p itself, wider, and tighter ones fold), sweeps up to ``turn`` turns."""
    x, y, h = *rng.uniform(-50.0, 50.0, 2), rng.uniform(-math.pi, math.pi)
    out = []
    for _ in range(n):
        if rng.random() < 0.4:
            length = rng.uniform(0.5, 30.0)
            seg = Line((x, y), (x + length * math.cos(h), y + length * math.sin(h)))
        else:
            radius = float(rng.choice(radii))
            side = 1.0 if rng.random() < 0.5 else -1.0
            sweep = side * rng.uniform(0.05, turn) * 2.0 * math.pi
            centre = (x - side * radius * math.sin(h), y + side * radius * math.cos(h))
            seg = Arc(centre, radius, h - side * math.pi / 2.0, sweep)
        out.append(seg)
        (x, y), h = seg.end, seg.end_heading_rad
    return out


def _same(got, want) -> None:
    assert got.is_valid
    gap = shapely.symmetric_difference(got, want).area
    assert gap <= 1e-9 * want.area + 1e-9, (gap, want.area)


@pytest.mark.parametrize("seed", range(6))
def test_band_is_the_union_of_the_footprints(seed, monkeypatch):
    """Seeded random paths, some coming back over themselves (their band overlaps: the union is
    taken instead), some with arcs tighter than the boom (no band): always the union's area and
    shape; and most bands are used as built, so the test weighs the band itself."""
    rng = np.random.default_rng(seed)
    kinds = [((R_P, 3.3, 8.0, 25.0), 0.2), ((R_P, 3.3, 8.0, 25.0), 0.2), ((R_P, 6.0), 0.95), ((1.0, R_P, 6.0), 0.3)]
    paths = [_path(rng, int(rng.integers(1, 9)), *kinds[k % 4]) for k in range(40)]
    polys = [footprints(p, R_P) for p in paths]
    unions = []
    real_union = shapely.union_all

    def counted(geoms, *args, **kwargs):
        unions.append(len(geoms))
        return real_union(geoms, *args, **kwargs)

    monkeypatch.setattr(bands.shapely, "union_all", counted)
    got, disjoint = swath_unions(paths, polys, R_P)
    monkeypatch.undo()
    for g, p in zip(got, polys):
        _same(g, shapely.union_all(p))
    assert 0 < len(unions) < 25  # some paths overlap themselves or fold: those fall back
    # a path said to overlap nowhere: its footprints' areas add up to the union's (coverage
    # counts its layers by that); of the others, some do overlap
    extra = np.array([shapely.area(p).sum() - shapely.union_all(p).area for p in polys])
    assert disjoint.any() and not disjoint.all()
    assert np.all(np.abs(extra[disjoint]) <= 1e-9 * np.array([shapely.union_all(p).area for p in polys])[disjoint])
    assert (extra[~disjoint] > 1e-3).any()


def test_a_pass_split_in_blocks_keeps_its_blocks_apart():
    """Pieces that do not continue one another (the pump off between them) are separate runs:
    apart, a multipolygon of their bands; meeting, their union."""
    a = [Line((0.0, 0.0), (10.0, 0.0)), Arc((10.0, 5.0), 5.0, -math.pi / 2.0, 1.0)]
    far = [Line((40.0, 0.0), (60.0, 0.0))]
    near = [Line((12.0, 1.0), (30.0, 1.0))]
    for group, apart in ((a + far, True), (a + near, False)):
        got, disjoint = swath_unions([group], [footprints(group, R_P)], R_P)
        _same(got[0], shapely.union_all(footprints(group, R_P)))
        assert disjoint.tolist() == [apart]
    assert swath_unions([a + far], [footprints(a + far, R_P)], R_P)[0][0].geom_type == "MultiPolygon"


def test_pieces_at_an_angle_are_not_one_band():
    """A corner (no tangent joint) is no band: the union is taken, its notch kept."""
    group = [Line((0.0, 0.0), (10.0, 0.0)), Line((10.0, 0.0), (10.0, 10.0))]
    got, disjoint = swath_unions([group], [footprints(group, R_P)], R_P)
    _same(got[0], shapely.union_all(footprints(group, R_P)))
    assert not disjoint[0]  # the corner's footprints overlap


def test_bands_side_by_side_keep_their_first_points():
    """Two passes side by side, flown the same way from the same line: the first band's last
    point is the second's first. Each band keeps all its corners (the rings are built together)."""
    groups = [[Line((x, 0.0), (x, 10.0)), Line((x, 10.0), (x, 20.0))] for x in (0.0, 2 * R_P)]
    polys = [footprints(g, R_P) for g in groups]
    got, disjoint = swath_unions(groups, polys, R_P)
    for g, p in zip(got, polys):
        _same(g, shapely.union_all(p))
        assert g.area == pytest.approx(2 * R_P * 20.0)
    assert disjoint.tolist() == [True, True]


def _paths_of(seed: int) -> list:
    rng = np.random.default_rng(seed)
    kinds = [((R_P, 3.3, 8.0, 25.0), 0.2), ((R_P, 3.3, 8.0, 25.0), 0.2), ((R_P, 6.0), 0.95), ((1.0, R_P, 6.0), 0.3)]
    return [_path(rng, int(rng.integers(1, 9)), *kinds[k % 4]) for k in range(40)]


def test_union_of_a_paths_swaths_keeps_every_part():
    """GEOS's union of swaths touching end to end can lose whole pieces (libgeos/geos#1344; these
    seeds held such paths with GEOS 3.13 and 3.14): ``union_of`` always has the area of the
    union on a nanometre grid, and where GEOS's own union is right it is that union itself. Every
    path of the first seed, and of the others the one whose union GEOS 3.14.1 gets wrong."""
    lossy = {9: 21, 30: 30, 38: 27, 43: 10, 49: 19, 51: 28}  # seed: path (GEOS 3.14.1)
    cases = [*_paths_of(9), *(_paths_of(seed)[i] for seed, i in lossy.items() if seed != 9)]
    lost = 0
    for path in cases:
        polys = footprints(path, R_P)
        if len(polys) < 2:
            continue
        got, plain = bands.union_of(polys), shapely.union_all(polys)
        snapped = shapely.union_all(polys, grid_size=1e-9).area
        assert got.area == pytest.approx(snapped, rel=1e-9)
        assert float(shapely.area(shapely.difference(polys, got)).sum()) < 1e-6
        assert not shapely.is_prepared(got)  # coverage's threads share it: GEOS builds indexes lazily
        if abs(plain.area - snapped) <= 1e-9 * snapped:
            assert shapely.to_wkb(got) == shapely.to_wkb(plain)
        else:
            lost += 1
    if shapely.geos_version == (3, 14, 1):  # the paths chosen are those its union loses a piece of
        assert lost == len(lossy)


def test_union_of_takes_the_union_again_where_a_part_is_lost(monkeypatch):
    """A union that misses a piece of one part across its width (as GEOS's does above) is taken
    again on the grid."""
    path = [Line((0.0, 0.0), (10.0, 0.0)), Line((10.0, 0.0), (25.0, 0.0)), Line((25.0, 0.0), (31.0, 0.0))]
    polys = footprints(path, R_P)
    real = shapely.union_all

    def losing(geoms, grid_size=None, **kw):
        whole = real(geoms, grid_size=grid_size, **kw)
        return whole if grid_size else whole.difference(shapely.box(12.0, -3.0, 14.5, 3.0))  # across the second

    monkeypatch.setattr(bands.shapely, "union_all", losing)
    got = bands.union_of(polys)
    assert got.area == pytest.approx(31.0 * 2 * R_P, rel=1e-9)
