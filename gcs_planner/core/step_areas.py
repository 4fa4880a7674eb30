"""Exact areas of a polygon under stretches of a swath along lines and arcs, in closed form.

A stretch of a line's swath is the slab s in [a, b], |t| <= r_p of the line's own frame; a
stretch of an arc's swath is the annular sector R +- r_p between two angles. Both areas come
from Green's theorem on the polygon's oriented edges alone, for every edge and stretch at once
(numpy), with no overlay: the cut lines (s = c, or rays from the arc's centre) add nothing to
the boundary integral, so only the polygon's own edges, clipped to the stretch, count.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .segments import Arc, Segment, swath_bounds

__all__ = ["ring_edges", "ring_edges_of", "strip_areas", "annulus_areas", "piece_parts", "swath_step_areas"]

BoxCut = Callable[[np.ndarray], np.ndarray]  # (n, 4) box bounds -> the geometry in each box
Part = tuple[int, np.ndarray, np.ndarray, np.ndarray]  # a piece, its stretches, their start and end in it
Run = tuple[np.ndarray, np.ndarray, list[tuple[Part, float]]]  # a line's origin, unit vector, parts and offsets

_FLAT = 1e-6  # t-ramps flatter than this along an edge: the clamp taken at the middle
_HALF_TURN = 3.0  # arcs sweeping less (rad) have a convex wedge: edges outside it are left out
_BOX_PAD_M = 0.01  # an arc's geometry is cut to a box this much wider than its swath
_KEY = 16.0  # > 3 pi: stretches keyed arc * _KEY + angle sort by arc, then angle
_SAME_DIR = 1e-12  # line pieces this parallel (unit vectors) and
_SAME_LINE_M = 1e-9  # this close to one line share one slab sweep
_ANGLE_EPS = 1e-9  # an edge's angular range widened by this (rad): wedges it touches are kept


def ring_edges(geom: BaseGeometry) -> np.ndarray:
    """(E, 4) edges (x0, y0, x1, y1) of the polygons in ``geom``, shells counter-clockwise,
    holes clockwise; lines and points in ``geom`` have no area and are left out."""
    return ring_edges_of(np.array([geom], dtype=object))[0]


def ring_edges_of(geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``ring_edges`` of each of ``geoms`` in one pass: the edges, in the order of ``geoms``, and
    the index of the geometry each comes from."""
    parts, owner = shapely.get_parts(geoms, return_index=True)
    area = shapely.get_type_id(parts) == 3
    parts, owner = parts[area], owner[area]
    if not len(parts):
        return np.zeros((0, 4)), np.zeros(0, dtype=int)
    rings, ring_owner = shapely.get_rings(shapely.orient_polygons(parts), return_index=True)
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return np.column_stack((xy[:-1][same], xy[1:][same])), owner[ring_owner[ring[:-1][same]]]


def _clamped_ramp_integral(ta: np.ndarray, tb: np.ndarray, r: float) -> np.ndarray:
    """Mean of clamp(t, -r, r) for t running linearly from ``ta`` to ``tb``."""
    if math.isinf(r):
        return np.asarray(0.5 * (ta + tb))

    def antiderivative(t: np.ndarray) -> np.ndarray:
        at = np.abs(t)
        return np.asarray(np.where(at <= r, 0.5 * t * t, r * at - 0.5 * r * r))

    dt = tb - ta
    flat = np.abs(dt) < _FLAT
    ramp = (antiderivative(tb) - antiderivative(ta)) / np.where(flat, 1.0, dt)
    return np.asarray(np.where(flat, np.clip(0.5 * (ta + tb), -r, r), ramp))


def strip_areas(
    edges: np.ndarray,
    origin: np.ndarray,
    u: np.ndarray,
    r: float,
    a: np.ndarray,
    b: np.ndarray,
    edge_group: np.ndarray | None = None,
    groups: int = 1,
) -> np.ndarray:
    """Area of the polygon with oriented ``edges`` inside each slab a_j <= s <= b_j, |t| <= r,
    where s runs along the unit vector ``u`` from ``origin`` and t square to it (r may be inf;
    the slabs sorted and disjoint).

    Green's theorem with the field (-clamp(t, -r, r), 0): its curl is 1 inside |t| <= r and 0
    outside, and a cut s = c has ds = 0, so the area with s <= c is minus the integral of
    clamp(t) ds along the edges clipped to s <= c. An edge wholly before a slab adds the same
    to both its ends, one wholly after adds nothing: each slab needs only the edges that
    overlap it in s, paired with it in bulk.

    ``edge_group`` (sorted) and ``groups``: the edges of several polygons at once; the result
    is then (groups, len(a)), row g the areas of the polygon of the edges in group g.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not len(a) or not len(edges):
        return np.zeros(len(a)) if edge_group is None else np.zeros((groups, len(a)))
    n = np.array([-u[1], u[0]])
    p0, p1 = edges[:, :2] - origin, edges[:, 2:] - origin
    s0, s1, t0, t1 = p0 @ u, p1 @ u, p0 @ n, p1 @ n
    first = np.searchsorted(b, np.minimum(s0, s1), side="left")
    count = np.maximum(np.searchsorted(a, np.maximum(s0, s1), side="right") - first, 0)
    edge = np.repeat(np.arange(len(s0)), count)
    slab = np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count) + first[edge]
    s0, s1, t0, t1 = s0[edge], s1[edge], t0[edge], t1[edge]
    ds = s1 - s0
    slope = np.divide(t1 - t0, ds, out=np.zeros_like(ds), where=ds != 0.0)

    def below(c: np.ndarray) -> np.ndarray:
        lo, hi = np.minimum(s0, c), np.minimum(s1, c)
        ta, tb = t0 + (lo - s0) * slope, t0 + (hi - s0) * slope
        return np.asarray(-(hi - lo) * _clamped_ramp_integral(ta, tb, r))

    if edge_group is None:
        return np.bincount(slab, below(b[slab]) - below(a[slab]), minlength=len(a))
    out = edge_group[edge] * len(a) + slab
    return np.bincount(out, below(b[slab]) - below(a[slab]), minlength=groups * len(a)).reshape(groups, len(a))


def _angle(ux: np.ndarray, uy: np.ndarray, vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """Signed angle from u to v (each < pi from the origin's view)."""
    return np.asarray(np.arctan2(ux * vy - uy * vx, ux * vx + uy * vy))


def _disk_terms(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray, radius: float) -> np.ndarray:
    """Signed area of the triangle (origin, p, q) inside the disk of ``radius`` about the origin:
    the triangle along the chord inside the circle, circular sectors where the edge is outside."""
    dx, dy = qx - px, qy - py
    a = dx * dx + dy * dy
    b = px * dx + py * dy
    c = px * px + py * py - radius * radius
    disc = b * b - a * c
    cut = (a > 0.0) & (disc > 0.0)
    root = np.sqrt(np.where(cut, disc, 0.0))
    den = np.where(a > 0.0, a, 1.0)
    t1 = np.where(cut, np.clip((-b - root) / den, 0.0, 1.0), 0.0)
    t2 = np.where(cut, np.clip((-b + root) / den, 0.0, 1.0), 0.0)
    m1x, m1y, m2x, m2y = px + t1 * dx, py + t1 * dy, px + t2 * dx, py + t2 * dy
    r2 = 0.5 * radius * radius
    return np.asarray(r2 * _angle(px, py, m1x, m1y) + 0.5 * (m1x * m2y - m1y * m2x) + r2 * _angle(m2x, m2y, qx, qy))


def _wedge_clip(fa: np.ndarray, fb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The t range (lo, hi) of an edge where the linear f(t) (fa at 0, fb at 1) is >= 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        star = fa / (fa - fb)
    lo = np.where(fa >= 0.0, 0.0, np.where(fb > fa, star, 1.0))
    hi = np.where(fb >= 0.0, 1.0, np.where(fa > fb, star, 0.0))
    return lo, hi


def annulus_areas(
    edges: np.ndarray,
    edge_group: np.ndarray,
    arcs: Sequence[Arc],
    arc_group: np.ndarray,
    r_p: float,
    which: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
) -> np.ndarray:
    """Area inside the annular sector R +- r_p of the arc ``arcs[which_j]`` between its
    distances a_j and b_j of the polygon whose oriented edges are those of ``edges`` in the
    arc's group (``edge_group`` = ``arc_group``), for every j at once (each stretch shorter
    than pi R; every R >= r_p).

    The area in a wedge and a disk is the sum over the edges clipped to the wedge of their
    triangle with the centre inside the disk (the rays bounding the wedge add nothing); an edge
    through the centre adds nothing, however it is clipped. A group must hold every edge of the
    geometry its arcs' wedges meet (e.g. the geometry cut to a box round the outer circles).
    """
    if not len(a) or not len(edges):
        return np.zeros(len(a))
    radius = np.array([arc.radius_m for arc in arcs])
    if (radius < r_p).any():
        raise ValueError(f"an arc tighter than the swath (R {radius.min()} < r_p {r_p}) has no annular sector")
    # (arc, edge) pairs within each group (edges sorted by group)
    first = np.searchsorted(edge_group, arc_group, side="left")
    n = np.searchsorted(edge_group, arc_group, side="right") - first
    ai = np.repeat(np.arange(len(arcs)), n)
    ei = np.arange(len(ai)) - np.repeat(np.cumsum(n) - n, n) + first[ai]
    centre = np.array([arc.center for arc in arcs])[ai]
    start = np.array([arc.start_angle_rad for arc in arcs])[ai]
    sweep = np.array([arc.sweep_rad for arc in arcs])[ai]
    # each arc's frame: centre at the origin, the arc starting on +x, turning counter-clockwise
    # (a right turn mirrored, its edges reversed so that the rings keep their orientation)
    c, s = np.cos(start), np.sin(start)
    e = edges[ei]
    ex0, ey0, ex1, ey1 = e[:, 0] - centre[:, 0], e[:, 1] - centre[:, 1], e[:, 2] - centre[:, 0], e[:, 3] - centre[:, 1]
    x0, y0, x1, y1 = ex0 * c + ey0 * s, ey0 * c - ex0 * s, ex1 * c + ey1 * s, ey1 * c - ex1 * s
    right = sweep < 0.0
    x0, x1 = np.where(right, x1, x0), np.where(right, x0, x1)
    y0, y1 = np.where(right, -y1, y0), np.where(right, -y0, y1)
    # only edges that reach beyond the inner circle and, for arcs under a half turn, into the
    # arc's own wedge add anything
    r_in = radius[ai] - r_p
    keep = np.maximum(x0 * x0 + y0 * y0, x1 * x1 + y1 * y1) > r_in * r_in
    turn = np.abs(sweep)
    lo1, hi1 = _wedge_clip(y0, y1)
    lo2, hi2 = _wedge_clip(x0 * np.sin(turn) - y0 * np.cos(turn), x1 * np.sin(turn) - y1 * np.cos(turn))
    keep &= (turn >= _HALF_TURN) | (np.minimum(hi1, hi2) >= np.maximum(lo1, lo2))
    ai, x0, y0, x1, y1 = ai[keep], x0[keep], y0[keep], x1[keep], y1[keep]
    # (pair, stretch) for the stretches of the pair's arc whose wedge the edge's angular range
    # [u, v] meets (or [u - 2 pi, v - 2 pi], past the arc's start); stretches sorted by arc,
    # then angle, their keys arc * _KEY + angle
    order = np.lexsort((a, which))
    key_lo = which[order] * _KEY + a[order] / radius[which[order]]
    key_hi = which[order] * _KEY + b[order] / radius[which[order]]
    start_angle = np.arctan2(y0, x0)
    span = _angle(x0, y0, x1, y1)
    u = np.mod(np.where(span >= 0.0, start_angle, start_angle + span), 2 * np.pi)
    v = u + np.abs(span)
    block = np.searchsorted(key_lo, ai * _KEY - 1.0)
    block_end = np.searchsorted(key_lo, (ai + 1) * _KEY - 1.0)
    lo_1 = np.searchsorted(key_hi, ai * _KEY + u - _ANGLE_EPS, side="left")
    hi_1 = np.minimum(np.searchsorted(key_lo, ai * _KEY + v + _ANGLE_EPS, side="right"), block_end)
    lo_2 = np.maximum(np.searchsorted(key_hi, ai * _KEY + u - 2 * np.pi - _ANGLE_EPS, side="left"), block)
    hi_2 = np.minimum(np.searchsorted(key_lo, ai * _KEY + v - 2 * np.pi + _ANGLE_EPS, side="right"), lo_1)
    lo_all = np.concatenate((lo_1, lo_2))
    n = np.maximum(np.concatenate((hi_1, hi_2)) - lo_all, 0)
    pair = np.repeat(np.tile(np.arange(len(ai)), 2), n)
    j = order[np.arange(len(pair)) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo_all, n)]
    ai, px0, py0, px1, py1 = ai[pair], x0[pair], y0[pair], x1[pair], y1[pair]
    alpha, beta = a[j] / radius[ai], b[j] / radius[ai]
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    # the wedge: left of the ray at alpha, right of the ray at beta
    lo1, hi1 = _wedge_clip(ca * py0 - sa * px0, ca * py1 - sa * px1)
    lo2, hi2 = _wedge_clip(px0 * sb - py0 * cb, px1 * sb - py1 * cb)
    lo, hi = np.maximum(lo1, lo2), np.minimum(hi1, hi2)
    hi = np.maximum(hi, lo)
    dx, dy = px1 - px0, py1 - py0
    px, py, qx, qy = px0 + lo * dx, py0 + lo * dy, px0 + hi * dx, py0 + hi * dy
    ring = _disk_terms(px, py, qx, qy, radius[ai] + r_p) - _disk_terms(px, py, qx, qy, radius[ai] - r_p)
    return np.bincount(j, ring, minlength=len(a))


def piece_parts(segs: Sequence[Segment], lo: np.ndarray, hi: np.ndarray) -> list[Part]:
    """The stretches [lo_j, hi_j] (path distances, sorted) cut at the pieces' joints: per piece
    k that holds some, (k, which stretches, their start and end in the piece's own distance).
    Found for every piece at once."""
    lengths = np.array([seg.length_m for seg in segs])
    ends = np.cumsum(lengths)
    starts = ends - lengths
    j0 = np.searchsorted(hi, starts, side="right")
    count = np.maximum(np.searchsorted(lo, ends, side="left") - j0, 0)
    k = np.repeat(np.arange(len(segs)), count)  # each (piece, stretch) pair: its piece and stretch
    j = np.arange(len(k)) - np.repeat(np.cumsum(count) - count, count) + np.repeat(j0, count)
    a = np.maximum(lo[j], starts[k]) - starts[k]
    b = np.minimum(hi[j], ends[k]) - starts[k]
    real = b > a
    k, j, a, b = k[real], j[real], a[real], b[real]
    if not len(k):
        return []
    cut = np.flatnonzero(np.diff(k)) + 1
    first, last = np.concatenate(([0], cut)), np.concatenate((cut, [len(k)]))
    return [(kk, j[f:e], a[f:e], b[f:e]) for kk, f, e in zip(k[first].tolist(), first.tolist(), last.tolist())]


def swath_step_areas(
    segs: Sequence[Segment],
    lo: np.ndarray,
    hi: np.ndarray,
    geoms: Sequence[BaseGeometry],
    r_p: float,
    box_cuts: Sequence[BoxCut | None] = (),
    parts: list[Part] | None = None,
) -> np.ndarray:
    """(len(geoms), len(lo)) areas of each of ``geoms`` under the swath (2 r_p, square to the
    track) of the path ``segs`` between the distances lo_j and hi_j (sorted, disjoint).

    Every arc must be at least r_p in radius (its swath an annular sector). Consecutive arcs
    (one detour) share one cut of each geometry to a box round their outer circles: by
    ``box_cuts[g]`` where given (the same geometry cut to each box of an (n, 4) array of bounds,
    e.g. ``coverage.LocalClip.boxes``, quicker than an overlay of the whole), else by overlay.
    ``parts``: ``piece_parts(segs, lo, hi)`` when the caller has it already.
    """
    out = np.zeros((len(geoms), len(lo)))
    parts = piece_parts(segs, lo, hi) if parts is None else parts
    lines = [p for p in parts if not isinstance(segs[p[0]], Arc)]
    detours: list[list[Part]] = []
    for p in parts:
        if isinstance(segs[p[0]], Arc):
            if detours and detours[-1][-1][0] == p[0] - 1:
                detours[-1].append(p)
            else:
                detours.append([p])
    boxes = [swath_bounds([segs[k] for k, *_ in detour], r_p, _BOX_PAD_M) for detour in detours]
    # every detour's arcs in every geometry at once: group g * len(detours) + d
    # an exact overlay with every detour's box at once (GEOS's clip_by_rect fails on some rings)
    cut = shapely.box(*np.array(boxes).reshape(-1, 4).T) if boxes else np.zeros(0, dtype=object)
    pieces = cut
    if boxes:
        by = list(box_cuts) + [None] * (len(geoms) - len(box_cuts))
        bounds = np.array(boxes).reshape(-1, 4)
        pieces = np.concatenate(
            [np.asarray(shapely.intersection(geom, cut)) if f is None else f(bounds) for geom, f in zip(geoms, by)]
        )
    near, edge_group = ring_edges_of(pieces)
    arc_parts = [p for detour in detours for p in detour]
    arc_detour = np.concatenate([np.full(len(detour), d) for d, detour in enumerate(detours)] or [np.zeros(0, int)])
    per_arc = np.array([len(p[1]) for p in arc_parts], dtype=int)
    if lines:
        edges, group = ring_edges_of(np.array(geoms, dtype=object))
        for origin, u, run in _collinear(segs, lines):
            j = np.concatenate([p[1] for p, _ in run])
            a = np.concatenate([p[2] + off for p, off in run])
            b = np.concatenate([p[3] + off for p, off in run])
            areas = strip_areas(edges, origin, u, r_p, a, b, group, len(geoms))
            np.add.at(out.T, j, areas.T)  # a step may span two pieces: both add to it
    if arc_parts:
        n_g = len(geoms)
        arcs = [segs[k] for _ in range(n_g) for k, *_ in arc_parts]
        arc_group = np.concatenate([g * len(detours) + arc_detour for g in range(n_g)])
        which = np.repeat(np.arange(len(arcs)), np.tile(per_arc, n_g))
        j = np.concatenate([p[1] for p in arc_parts])
        flat = np.concatenate([g * len(lo) + j for g in range(n_g)])
        a = np.tile(np.concatenate([p[2] for p in arc_parts]), n_g)
        b = np.tile(np.concatenate([p[3] for p in arc_parts]), n_g)
        areas = annulus_areas(near, edge_group, arcs, arc_group, r_p, which, a, b)  # type: ignore[arg-type]
        np.add.at(out.reshape(-1), flat, areas)
    return out


def _collinear(segs: Sequence[Segment], lines: list[Part]) -> list[Run]:
    """The line parts in runs along one line (a pass's pieces between its detours): per run the
    first piece's start and unit vector, and each part with its piece's offset along that line,
    so that one slab sweep over the edges serves the whole run."""
    runs: list[Run] = []
    end = 0.0
    for p in lines:
        seg = segs[p[0]]
        start = np.asarray(seg.start, dtype=float)
        u = (np.asarray(seg.end, dtype=float) - start) / seg.length_m
        if runs:
            origin, u0, run = runs[-1]
            rel = start - origin
            off = float(rel @ u0)
            if (
                np.abs(u - u0).max() < _SAME_DIR
                and abs(rel[0] * u0[1] - rel[1] * u0[0]) < _SAME_LINE_M
                and off >= end - _SAME_LINE_M
            ):
                run.append((p, off))
                end = off + seg.length_m
                continue
        runs.append((start, u, [(p, 0.0)]))
        end = seg.length_m
    return runs
