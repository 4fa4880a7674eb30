"""The union of a path's swath pieces as one band polygon, without an overlay (pure: no I/O).

Consecutive pieces of a flown path meet along the boom: a line's rectangle ends where the next
arc's annular sector starts. A run of pieces that continue one another therefore sweeps a band
whose boundary is the footprints' left sides forward and their right sides back. Where that
band is a valid polygon with the footprints' total area (no piece overlaps another: the path
does not come back within a swath of itself), it is their union, built from their own vertices
in linear time; GEOS unions only what fails that test. A pass's swath is unioned three times
per plan (section control, pass control's skip and coverage), and for a field of trees the
overlay was the single largest cost of both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .segments import Arc, Segment

__all__ = ["swath_unions", "union_of"]

_JOIN_M = 1e-7  # pieces continue one another: the next starts this close to where one ends
_JOIN_RAD = 1e-7  # and heading this close to its end heading
_AREA_REL = 1e-9  # a band whose area is the footprints' within this share has no overlap
_SNAP_M = 1e-9  # the grid a union is taken again on where GEOS's own lost a part
_CHECK_M = 2.0  # a union is checked to reach the parts' edges at points this far apart
_REACH_M = 1e-7  # and to within this (a correct union's edges are the parts' to a few ulps)


def swath_unions(
    groups: Sequence[Sequence[Segment]], polys: Sequence[np.ndarray], spray_radius_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The union of ``polys[g]`` (the footprints of the pieces ``groups[g]``, a path's pieces in
    order, as ``coverage.footprints`` builds them) for each group g, and whether the group's
    footprints overlap nowhere (their union's area is the sum of theirs, on any target too:
    bands that passed the test, apart from one another)."""
    runs: list[tuple[int, list[int]]] = []  # (group, its pieces' positions in the group)
    for g, segs in enumerate(groups):
        for k, seg in enumerate(segs):
            if runs and runs[-1][0] == g and _continues(segs[k - 1], seg, spray_radius_m):
                runs[-1][1].append(k)
            else:
                runs.append((g, [k]))
    bands = _bands([(groups[g], polys[g], ks) for g, ks in runs], spray_radius_m)
    ok = np.ones(len(runs), dtype=bool)  # a run of one piece is its footprint
    many = np.flatnonzero([len(ks) > 1 for _, ks in runs])
    if len(many):
        whole = np.array([float(shapely.area(polys[runs[i][0]][runs[i][1]]).sum()) for i in many])
        ok[many] = shapely.is_valid(bands[many]) & (
            np.abs(shapely.area(bands[many]) - whole) <= _AREA_REL * whole + 1e-12
        )
    parts: list[list[BaseGeometry]] = [[] for _ in groups]
    disjoint = np.ones(len(groups), dtype=bool)
    for (g, ks), band, good in zip(runs, bands, ok.tolist()):
        parts[g].append(band if good else union_of(polys[g][ks]))
        disjoint[g] &= good
    out = np.empty(len(groups), dtype=object)
    for g, p in enumerate(parts):
        out[g], apart = _join(p)
        disjoint[g] &= apart
    return out, disjoint


def _continues(a: Segment, b: Segment, r: float) -> bool:
    """``b`` starts where ``a`` ends, heading on, both sweeping a band (no arc tighter than the boom)."""
    if any(isinstance(s, Arc) and s.radius_m < r for s in (a, b)):
        return False
    if a.length_m <= 0.0 or b.length_m <= 0.0 or math.dist(a.end, b.start) > _JOIN_M:
        return False
    turn = (b.start_heading_rad - a.end_heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    return abs(turn) <= _JOIN_RAD


def _bands(runs: list[tuple[Sequence[Segment], np.ndarray, list[int]]], r: float) -> np.ndarray:
    """Each run's band: its footprints' left sides forward, then their right sides backward (a
    run of one piece: its footprint)."""
    out = np.empty(len(runs), dtype=object)
    many = [i for i, (_, _, ks) in enumerate(runs) if len(ks) > 1]
    for i, (_, polys, ks) in enumerate(runs):
        if len(ks) == 1:
            out[i] = polys[ks[0]]
    if not many:
        return out
    pieces = np.concatenate([runs[i][1][runs[i][2]] for i in many])
    xy, owner = shapely.get_coordinates(shapely.get_exterior_ring(pieces), return_index=True)
    ends = np.cumsum(np.bincount(owner, minlength=len(pieces)))
    at = 0
    sides: list[np.ndarray] = []  # every band's ring, side by side
    sizes: list[int] = []
    for i in many:
        segs, _, ks = runs[i]
        left, right = [], []
        for k in ks:
            ring = xy[(ends[at - 1] if at else 0) : ends[at] - 1]  # less the closing point
            at += 1
            seg = segs[k]
            # a line's rectangle: left start, left end, right end, right start; an arc's sector:
            # its outer side forward, its inner side back (on the left of a left turn), or, for an
            # arc of radius r_p, the centre alone
            half = len(ring) - 1 if isinstance(seg, Arc) and seg.radius_m == r else len(ring) // 2
            a, b = ring[:half], ring[half:][::-1]
            left_turn = isinstance(seg, Arc) and seg.sweep_rad > 0.0
            left.append(b if left_turn else a)
            right.append(a if left_turn else b)
        band = left + [side[::-1] for side in reversed(right)]  # the right sides backward
        sides += band
        sizes.append(sum(len(side) for side in band))
    ring = np.concatenate(sides)
    # where pieces meet, their ends are the same point to a few ulps: one vertex, not a zigzag
    keep = np.concatenate(([True], np.hypot(*np.diff(ring, axis=0).T) > _JOIN_M))
    keep[np.cumsum(sizes)[:-1]] = True  # (each band's first point: no step from the band before)
    band_of = np.repeat(np.arange(len(many)), sizes)
    out[many] = shapely.polygons(shapely.linearrings(ring[keep], indices=band_of[keep]))
    return out


def union_of(polys: Sequence[BaseGeometry] | np.ndarray) -> BaseGeometry:
    """The union of ``polys``; one polygon is its own (GEOS would rebuild it).

    GEOS can drop polygons, or parts of them, from the union of swaths that touch end to end
    (libgeos/geos#1344). So the union must reach every vertex of ``polys``, a point every 2 m
    along their edges and a point inside each; where it does not, it is taken again on a
    nanometre grid, whose snap rounding is robust. (A loss wholly inside a part, away from those
    points, would pass; the losses seen all reach a part's edge.)
    """
    if len(polys) == 1:
        return polys[0]
    out: BaseGeometry = shapely.union_all(polys)
    return out if _reaches_each(out, polys) else shapely.union_all(polys, grid_size=_SNAP_M)


def _reaches_each(union: BaseGeometry, polys: Sequence[BaseGeometry] | np.ndarray) -> bool:
    """Whether ``union`` reaches, to within rounding, the vertices of ``polys`` (those with an
    area), points ``_CHECK_M`` apart along their edges and a point inside each."""
    parts = np.asarray(polys, dtype=object)
    parts = parts[shapely.area(parts) > 0.0]
    if not len(parts):
        return True
    edges = shapely.get_coordinates(shapely.segmentize(parts, _CHECK_M))
    xy = np.vstack((edges, shapely.get_coordinates(shapely.point_on_surface(parts))))
    shapely.prepare(union)  # an index for the many points, dropped after: others may share the union
    try:
        # most points meet it exactly; the distance (slow against a collection) only for the rest
        off = xy[~shapely.intersects_xy(union, xy[:, 0], xy[:, 1])]
        return bool(shapely.dwithin(union, shapely.points(off), _REACH_M).all())
    finally:
        shapely.destroy_prepared(union)


def _join(parts: list[BaseGeometry]) -> tuple[BaseGeometry, bool]:
    """The union of a group's runs: as they are when they do not meet (a pass flown in blocks);
    and whether they do not."""
    if len(parts) == 1:
        return parts[0], True
    arr = np.array(parts, dtype=object)
    meet = shapely.intersects(arr[:, None], arr[None, :])
    apart = not np.triu(meet, 1).any() and all(p.geom_type == "Polygon" for p in parts)
    return (shapely.MultiPolygon(parts), True) if apart else (union_of(arr), False)
