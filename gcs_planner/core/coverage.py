"""True spray coverage: the swath footprint against the field (skip, overlap, outside).

The footprint of a spraying piece is the path buffered by r_p with flat ends (the boom is square
to the track). The target is the field less the obstacle zones (and holes). Overlap counts every
extra layer: sum of the pieces' areas on the target minus the area their union covers. (A single
arc tighter than r_p sweeps its inner side more than once; that self-overlap is not counted.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from .obstacles import Zone
from .segments import Line, Segment

__all__ = ["PassCoverage", "Coverage", "footprint", "target_area", "measure_coverage"]

_ARC_STEP_RAD = 0.005  # arc boundaries of swaths: within r (1 - cos 0.0025), a few micrometres


@dataclass(frozen=True, slots=True)
class PassCoverage:
    pass_index: int
    sprayed_m2: float  # footprint area on the target
    overlap_m2: float  # of it, on target already sprayed (earlier passes, in flight order)
    outside_m2: float  # footprint outside the field
    skip_m2: float  # the pass's nominal strip on the target that nothing sprayed


@dataclass(frozen=True, slots=True)
class Coverage:
    target_m2: float
    skip_area_m2: float
    overlap_area_m2: float
    outside_area_m2: float
    coverage_pct: float
    passes: tuple[PassCoverage, ...]
    skip: BaseGeometry  # the unsprayed target, for pictures
    overlap: BaseGeometry  # target sprayed more than once


def footprint(seg: Segment, spray_radius_m: float) -> Polygon:
    """One piece's swath: the area the boom (2 r_p, square to the track) sweeps along it.

    Built exactly, so that the swaths of consecutive pieces meet along the boom without gaps: a
    rectangle for a line; for an arc the annular sector R +- r_p, or, for an arc tighter than
    r_p, the sector of radius R + r_p plus the opposite sector of radius r_p - R that the inner
    end of the boom sweeps beyond the centre.
    """
    r = spray_radius_m
    if isinstance(seg, Line):
        (x0, y0), (x1, y1) = seg.start, seg.end
        h = math.atan2(y1 - y0, x1 - x0)
        nx, ny = -math.sin(h) * r, math.cos(h) * r
        return Polygon([(x0 + nx, y0 + ny), (x1 + nx, y1 + ny), (x1 - nx, y1 - ny), (x0 - nx, y0 - ny)])
    n = max(2, math.ceil(abs(seg.sweep_rad) / _ARC_STEP_RAD) + 1)
    a = seg.start_angle_rad + np.linspace(0.0, seg.sweep_rad, n)
    cx, cy = seg.center

    def ring(rad: float, ang: np.ndarray) -> np.ndarray:
        return np.column_stack((cx + rad * np.cos(ang), cy + rad * np.sin(ang)))

    outer = ring(seg.radius_m + r, a)
    if seg.radius_m > r:
        return Polygon(np.vstack([outer, ring(seg.radius_m - r, a[::-1])]))
    sector = Polygon(np.vstack([outer, [(cx, cy)]]))
    if seg.radius_m == r:
        return sector
    beyond = Polygon(np.vstack([ring(r - seg.radius_m, a + math.pi), [(cx, cy)]]))
    return sector.union(beyond)


def target_area(field: Polygon, zones: Sequence[Zone], holes: Sequence[Polygon] = ()) -> BaseGeometry:
    """The field less the zones and holes: what should get pesticide."""
    cut = [Point(z.center).buffer(z.radius_m, quad_segs=32) for z in zones] + list(holes)
    return field.difference(shapely.union_all(cut)) if cut else field


def measure_coverage(
    field: Polygon,
    target: BaseGeometry,
    pieces: Sequence[tuple[int, Segment]],
    spray_radius_m: float,
    strips: dict[int, BaseGeometry] | None = None,
) -> Coverage:
    """Coverage of the spraying ``pieces`` ((pass index, segment), in flight order).

    ``strips``: each pass's nominal swath (its pre-planned line buffered by r_p), to tell per pass
    what it left unsprayed.
    """
    shapely.prepare(target)
    by_pass: dict[int, list[Polygon]] = {}
    for k, seg in pieces:
        if seg.length_m > 1e-9:
            by_pass.setdefault(k, []).append(footprint(seg, spray_radius_m))
    union_so_far: BaseGeometry = Polygon()
    layers = 0.0
    per_pass = []
    for k, polys in by_pass.items():
        on_target = [p.intersection(target) for p in polys]
        area_layers = sum(p.area for p in on_target)
        mine = shapely.union_all(polys)
        mine_t = mine.intersection(target)
        overlap = area_layers - mine_t.area + mine_t.intersection(union_so_far).area
        outside = mine.difference(field).area
        per_pass.append([k, mine_t.area, overlap, outside])
        layers += area_layers
        union_so_far = union_so_far.union(mine)
    covered = union_so_far.intersection(target)
    skip = target.difference(union_so_far)
    overlap_total = layers - covered.area
    # where two or more layers lie: the pairwise intersections of the passes' footprints
    polys_all = [shapely.union_all(v) for v in by_pass.values()]
    over = _multi_covered(polys_all).intersection(target)
    passes = []
    for k, sprayed, ov, out in per_pass:
        strip_skip = strips[k].intersection(skip).area if strips and k in strips else 0.0
        passes.append(PassCoverage(k, sprayed, ov, out, strip_skip))
    total = target.area
    return Coverage(
        target_m2=total,
        skip_area_m2=skip.area,
        overlap_area_m2=overlap_total,
        outside_area_m2=union_so_far.difference(field).area,
        coverage_pct=100.0 * covered.area / total if total > 0 else 0.0,
        passes=tuple(passes),
        skip=skip,
        overlap=over,
    )


def _multi_covered(polys: list[BaseGeometry]) -> BaseGeometry:
    """Where at least two of ``polys`` overlap (for pictures; areas come from the layer count)."""
    if len(polys) < 2:
        return Polygon()
    tree = shapely.STRtree(polys)
    parts = []
    for i, p in enumerate(polys):
        for j in tree.query(p):
            if j > i:
                inter = p.intersection(polys[j])
                if not inter.is_empty:
                    parts.append(inter)
    return shapely.union_all(parts) if parts else Polygon()
