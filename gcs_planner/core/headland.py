"""Headland passes: sprayed rounds along the field's edge, corners rounded to the turn radius."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, Polygon
from shapely.geometry.polygon import orient

from .segments import Arc, Line, Segment, path_length, reversed_segments, sample_path, split_segment

__all__ = [
    "HeadlandOrder",
    "HeadlandRound",
    "Piece",
    "headland_rounds",
    "filleted_loop",
    "loop_from",
    "reversed_path",
    "cut",
]

_MIN_EDGE_M = 1e-6
_SIMPLIFY_M = 1e-3  # vertices this close to a straight line are dropped before the corners are rounded


LOOP_MIN_TURN_DEG = 30.0  # convex corners turning more than this get a corner loop (when allowed)


class HeadlandOrder(StrEnum):
    """When the headland is flown: before the passes or after them."""

    FIRST = "first"
    LAST = "last"


@dataclass(frozen=True, slots=True)
class HeadlandRound:
    """One sprayed round ``offset_m`` inside the field's edge: a closed, tangent-continuous loop of
    lines and arcs of radius >= the turn radius, counter-clockwise."""

    number: int  # 1 = the outermost round
    offset_m: float
    segments: tuple[Segment, ...]

    @property
    def length_m(self) -> float:
        return path_length(self.segments)


def headland_rounds(
    field: Polygon,
    rounds: int,
    spacing_m: float,
    turn_radius_m: float,
    loop_ok: Callable[[list[Segment]], bool] | None = None,
) -> tuple[list[HeadlandRound], list[str]]:
    """The headland rounds of ``field``: round k (from 1) ``(k - 1/2) spacing`` inside its edge.

    Without overlap that is r_p, 3 r_p, ...; with an overlap the outer swath reaches past the
    edge by half the overlap, as the passes reach over each other, so a tracking error does not
    leave the edge unsprayed. Corners: see ``filleted_loop`` (``loop_ok``).

    Returns the rounds that could be drawn and, for the others, why not (a round the offset splits
    into several parts, or whose edges are too short for corners at the turn radius).
    """
    out: list[HeadlandRound] = []
    notes: list[str] = []
    for k in range(rounds):
        offset = (k + 0.5) * spacing_m
        inner = field.buffer(-offset, join_style="mitre", mitre_limit=1e6)
        parts = [g for g in shapely.get_parts(inner) if isinstance(g, Polygon) and not g.is_empty]
        if len(parts) != 1:
            what = "nothing" if not parts else f"{len(parts)} separate parts"
            notes.append(f"headland round {k + 1} ({offset:g} m inside the edge) leaves {what}: not flown")
            continue
        loop = filleted_loop(parts[0], turn_radius_m, loop_ok)
        if loop is None or not _follows(loop, parts[0], turn_radius_m, spacing_m):
            notes.append(f"headland round {k + 1}: too narrow for corners at the {turn_radius_m:g} m turn radius")
            continue
        out.append(HeadlandRound(k + 1, offset, tuple(loop)))
    return out, notes


def _follows(loop: Sequence[Segment], polygon: Polygon, radius_m: float, spacing_m: float) -> bool:
    """True when ``loop`` keeps to ``polygon``'s outline: no point of the outline further from it
    than rounding the sharpest corner takes, plus half a spacing (merged short edges may shift it
    that much). Corner loops reach further out, but pass over their corner."""
    ring = orient(polygon.simplify(_SIMPLIFY_M), 1.0).exterior
    turn, _ = _corners(_vertices(ring), radius_m)
    sharpest = min(max(abs(d) for d in turn), math.radians(179.0))
    allowed = radius_m * (1.0 / math.cos(sharpest / 2.0) - 1.0) + spacing_m / 2.0
    outline = shapely.points(np.asarray(shapely.segmentize(ring, spacing_m / 4.0).coords))
    return bool(shapely.distance(outline, LineString(sample_path(loop, 0.05))).max() <= allowed)


def filleted_loop(
    polygon: Polygon, radius_m: float, loop_ok: Callable[[list[Segment]], bool] | None = None
) -> list[Segment] | None:
    """The exterior of ``polygon`` counter-clockwise, every corner replaced by an arc of ``radius_m``
    tangent to both edges; None when the edges are too short for that.

    An edge too short for the arcs at both its ends is merged away: its two corners become one
    at the intersection of the neighbouring edges (or their midpoint when those do not meet
    ahead), so the loop never turns tighter than ``radius_m``.

    ``loop_ok``: convex corners sharper than ``LOOP_MIN_TURN_DEG`` are flown as a corner loop
    instead (on past the corner, a turn of 360 degrees less the corner's the other way, back onto
    the next edge behind the corner), which sprays the corner an arc would cut off, wherever
    ``loop_ok`` accepts the loop's pieces (inside the flight area, clear of every zone).
    """
    ring = orient(polygon.simplify(_SIMPLIFY_M), 1.0).exterior
    pts = _vertices(ring)
    while len(pts) >= 3:
        turn, tangent = _corners(pts, radius_m)
        n = len(pts)
        loops = [_corner_loop(pts, i, turn[i], radius_m) if loop_ok is not None else None for i in range(n)]
        loops = [lp if lp is not None and loop_ok is not None and loop_ok(lp) else None for lp in loops]
        tangent = [0.0 if loops[i] is not None else tangent[i] for i in range(n)]
        lengths = [math.dist(pts[i], pts[(i + 1) % n]) for i in range(n)]
        need = [(tangent[i] + tangent[(i + 1) % n]) / max(lengths[i], _MIN_EDGE_M) for i in range(n)]
        worst = int(np.argmax(need))
        if need[worst] <= 1.0 + 1e-12:
            return _loop(pts, turn, tangent, radius_m, loops)
        pts = _merge_edge(pts, worst)
    return None


def _corner_loop(pts: Sequence[tuple[float, float]], i: int, turn: float, r: float) -> list[Segment] | None:
    """The corner loop at convex vertex ``i``: on to the tangent point past it, the loop, and back
    to the vertex along the next edge; None for a corner too gentle (or reflex) to need one."""
    if turn < math.radians(LOOP_MIN_TURN_DEG) or turn > math.pi - 1e-6:
        return None
    a, v, b = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
    h_in, h_out = math.atan2(v[1] - a[1], v[0] - a[0]), math.atan2(b[1] - v[1], b[0] - v[0])
    d = r * math.tan(turn / 2.0)  # = r / tan(interior / 2): where the loop's circle meets both edge lines
    t1 = (v[0] + d * math.cos(h_in), v[1] + d * math.sin(h_in))
    t2 = (v[0] - d * math.cos(h_out), v[1] - d * math.sin(h_out))
    center = (t1[0] + r * math.sin(h_in), t1[1] - r * math.cos(h_in))  # to the right of travel
    arc = Arc(center, r, math.atan2(t1[1] - center[1], t1[0] - center[0]), -(2.0 * math.pi - turn))
    return [Line(v, t1), arc, Line(t2, v)]


def _vertices(ring: LinearRing) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in np.asarray(ring.coords)[:-1]]


def _corners(pts: Sequence[tuple[float, float]], radius_m: float) -> tuple[list[float], list[float]]:
    """Signed heading change at each vertex (+ left) and the tangent length its arc takes of each edge."""
    n = len(pts)
    turn, tangent = [], []
    for i in range(n):
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        h_in = math.atan2(b[1] - a[1], b[0] - a[0])
        h_out = math.atan2(c[1] - b[1], c[0] - b[0])
        d = (h_out - h_in + math.pi) % (2 * math.pi) - math.pi
        turn.append(d)
        tangent.append(radius_m * math.tan(abs(d) / 2.0) if abs(d) < math.pi - 1e-9 else math.inf)
    return turn, tangent


def _merge_edge(pts: list[tuple[float, float]], i: int) -> list[tuple[float, float]]:
    """``pts`` with edge i -> i+1 collapsed into one corner."""
    n = len(pts)
    j = (i + 1) % n
    p0, p1, q0, q1 = pts[i - 1], pts[i], pts[j], pts[(j + 1) % n]
    d1 = (p1[0] - p0[0], p1[1] - p0[1])
    d2 = (q1[0] - q0[0], q1[1] - q0[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    corner = ((p1[0] + q0[0]) / 2.0, (p1[1] + q0[1]) / 2.0)
    if abs(den) > 1e-12:
        s = ((q0[0] - p0[0]) * d2[1] - (q0[1] - p0[1]) * d2[0]) / den
        x = (p0[0] + s * d1[0], p0[1] + s * d1[1])
        r = ((x[0] - q0[0]) * d2[0] + (x[1] - q0[1]) * d2[1]) / (d2[0] ** 2 + d2[1] ** 2)
        # the neighbouring edges' own corner, when it lies ahead of the one and before the other, near by
        if s >= 1.0 - 1e-9 and r <= 1e-9 and math.dist(x, corner) <= 4.0 * math.dist(p1, q0) + 1e-9:
            corner = x
    out = [p for k, p in enumerate(pts) if k not in (i, j)]
    out.insert(i if j > i else len(out), corner)
    return out


def _loop(
    pts: Sequence[tuple[float, float]],
    turn: Sequence[float],
    tangent: Sequence[float],
    r: float,
    loops: Sequence[list[Segment] | None],
) -> list[Segment]:
    n = len(pts)
    # each corner: where the loop enters it, its arc, where it leaves it
    corners: list[tuple[tuple[float, float], Arc | None, tuple[float, float]]] = []
    for i in range(n):
        loop = loops[i]
        if loop is not None:
            turn_arc = loop[1]
            assert isinstance(turn_arc, Arc)
            corners.append((loop[0].end, turn_arc, loop[2].start))
            continue
        if abs(turn[i]) < 1e-12:
            corners.append((pts[i], None, pts[i]))
            continue
        a, b = pts[i - 1], pts[i]
        h = math.atan2(b[1] - a[1], b[0] - a[0])
        ux, uy = math.cos(h), math.sin(h)
        t0 = (b[0] - tangent[i] * ux, b[1] - tangent[i] * uy)
        side = 1.0 if turn[i] > 0 else -1.0
        center = (t0[0] - side * r * uy, t0[1] + side * r * ux)
        fillet = Arc(center, r, math.atan2(t0[1] - center[1], t0[0] - center[0]), turn[i])
        corners.append((fillet.start, fillet, fillet.end))
    out: list[Segment] = []
    for i in range(n):
        _, piece, leave = corners[i]
        if piece is not None:
            out.append(piece)
        enter = corners[(i + 1) % n][0]
        if math.dist(leave, enter) > _MIN_EDGE_M:
            out.append(Line(leave, enter))
    return out


Piece = tuple[Segment, bool]  # a piece of a round, and whether it is sprayed (off where it goes round a zone)


def reversed_path(pieces: Sequence[Piece]) -> list[Piece]:
    """The same path flown the other way."""
    segs = reversed_segments([sg for sg, _ in pieces])
    return list(zip(segs, [sprayed for _, sprayed in reversed(pieces)], strict=True))


def loop_from(loop: Sequence[Piece], at_m: float) -> list[Piece]:
    """The closed ``loop`` flown from ``at_m`` metres along it, once round, back to that point."""
    total = sum(sg.length_m for sg, _ in loop)
    at = at_m % total if total > 0 else 0.0
    pos = 0.0
    for k, (sg, sprayed) in enumerate(loop):
        if at < pos + sg.length_m - 1e-9:
            if at <= pos + 1e-9:
                return [*loop[k:], *loop[:k]]
            head, tail = split_segment(sg, at - pos)
            return [(tail, sprayed), *loop[k + 1 :], *loop[:k], (head, sprayed)]
        pos += sg.length_m
    return list(loop)


def cut(path: Sequence[Piece], from_m: float, to_m: float) -> list[Piece]:
    """The stretch of ``path`` from ``from_m`` to ``to_m`` metres along it."""
    out: list[Piece] = []
    pos = 0.0
    for sg, sprayed in path:
        lo, hi = max(from_m, pos), min(to_m, pos + sg.length_m)
        if hi - lo > 1e-9:
            piece = sg
            if hi < pos + sg.length_m - 1e-9:
                piece = split_segment(piece, hi - pos)[0]
            if lo > pos + 1e-9:
                piece = split_segment(piece, lo - pos)[1]
            out.append((piece, sprayed))
        pos += sg.length_m
    return out
