"""Polygon rings as people write them: closed (first vertex repeated) or not, checked for what makes them no polygon."""

from __future__ import annotations

import math
from collections.abc import Sequence

from shapely.geometry import Polygon
from shapely.validation import explain_validity

__all__ = ["RingError", "RING_FORM", "open_ring"]

Point2 = tuple[float, float]

RING_FORM = ">= 3 distinct vertices in order, not crossing itself (the first vertex may be repeated at the end)"


class RingError(ValueError):
    """A ring that is not a polygon boundary; the message says what is wrong with it."""


def open_ring(points: Sequence[Point2]) -> tuple[Point2, ...]:
    """The ring without its closing vertex (and without repeated consecutive vertices).

    An unclosed ring keeps every vertex; a closed one loses only the repeated first vertex.
    Raises RingError for fewer than 3 distinct vertices, zero area or a self-intersection.

    >>> open_ring([(0, 0), (4, 0), (4, 3)])
    ((0, 0), (4, 0), (4, 3))
    >>> open_ring([(0, 0), (4, 0), (4, 3), (0, 0)])
    ((0, 0), (4, 0), (4, 3))
    """
    pts: list[Point2] = []
    for p in points:
        if not pts or p != pts[-1]:
            pts.append(p)
    while len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    if len(set(pts)) < 3:
        raise RingError(f"only {len(set(pts))} distinct vertices")
    poly = Polygon(pts)
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    span = max(max(xs) - min(xs), max(ys) - min(ys))
    if _sliver(pts, span):
        raise RingError("zero area (all vertices on one line)")
    if not poly.is_valid:
        raise RingError(f"not a simple polygon ({explain_validity(poly)})")
    return tuple(pts)


def _sliver(pts: list[Point2], span: float) -> bool:
    """Every vertex within 1e-4 of the span from the line through the two farthest-apart ones
    (scale-free, degrees or metres: a 300 m field 3 cm wide is a line)."""
    a = pts[0]
    b = max(pts, key=lambda p: (p[0] - a[0]) ** 2 + (p[1] - a[1]) ** 2)
    c = max(pts, key=lambda p: (p[0] - b[0]) ** 2 + (p[1] - b[1]) ** 2)
    length = math.dist(b, c)
    off = max(abs((c[0] - b[0]) * (p[1] - b[1]) - (c[1] - b[1]) * (p[0] - b[0])) / length for p in pts)
    return off <= 1e-4 * span
