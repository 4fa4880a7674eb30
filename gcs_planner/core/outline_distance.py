"""Exact clearance of lines and arcs from a polygon outline (a polygon obstacle's keep-out)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from .segments import Arc, Line, Segment, bounds

__all__ = ["outline_clearance", "arc_segment_distance", "ARC_BULGE_M"]

# The mission flies an arc as a polygon circumscribing it, up to the chord tolerance (0.1 m by
# default) outside it: an arc must keep this much from a polygon outline (the validator, which
# checks the legs themselves, allows 2 cm more).
ARC_BULGE_M = 0.15

# An arc is looked at inside the outline through points this close to it (sagitta): an intrusion
# shallower than this between two such points could go unseen; the clearance of an arc that stays
# outside is exact.
_ARC_SAG_M = 1e-4


def arc_segment_distance(arc: Arc, a: tuple[float, float], b: tuple[float, float]) -> float:
    """Exact distance between ``arc`` and the segment ``a``-``b`` (0 where they meet).

    The closest pair is an end of one of them, a crossing, or (both interior) on the normal of
    the segment through the arc's centre.
    """
    seg = Line(a, b)
    best = min(arc.distance_to(a), arc.distance_to(b), seg.distance_to(arc.start), seg.distance_to(arc.end))
    (cx, cy), r = arc.center, arc.radius_m
    dx, dy = b[0] - a[0], b[1] - a[1]
    den = dx * dx + dy * dy
    if den == 0.0:
        return best
    t = ((cx - a[0]) * dx + (cy - a[1]) * dy) / den
    fx, fy = a[0] + t * dx, a[1] + t * dy  # foot of the centre on the segment's line
    h = math.hypot(fx - cx, fy - cy)
    if 0.0 <= t <= 1.0 and h > 0.0 and arc.contains_angle(math.atan2(fy - cy, fx - cx)):
        best = min(best, abs(h - r))
    if h < r:  # the line crosses the circle: where, on the segment and on the arc?
        half = math.sqrt(r * r - h * h) / math.sqrt(den)
        for tt in (t - half, t + half):
            if 0.0 <= tt <= 1.0:
                px, py = a[0] + tt * dx, a[1] + tt * dy
                if arc.contains_angle(math.atan2(py - cy, px - cx)):
                    return 0.0
    return best


def outline_clearance(segments: Sequence[Segment], outline: Polygon, arc_slack_m: float = 0.0) -> float:
    """Distance from ``segments`` to ``outline`` (m); negative: how deep the path goes inside.

    Exact for a path outside the outline (touching is 0); inside, the depth is measured on points
    of the path every few centimetres (for the message; any depth is a violation). An arc whose
    circle the outline lies beyond counts ``arc_slack_m`` closer than it is (see ``ARC_BULGE_M``);
    one hugging a zone from outside (its centre in the zone) bulges away from it.
    """
    x0, y0, x1, y1 = outline.bounds
    ring = np.asarray(outline.exterior.coords)
    edges = list(zip(map(tuple, ring[:-1]), map(tuple, ring[1:])))
    best = math.inf
    for seg in segments:
        sx0, sy0, sx1, sy1 = bounds([seg])
        gap = max(x0 - sx1, sx0 - x1, y0 - sy1, sy0 - y1, 0.0)
        if gap - arc_slack_m >= best:
            continue  # its bounding box is further than the closest piece so far
        if isinstance(seg, Line):
            line = LineString([seg.start, seg.end])
            if shapely.relate_pattern(line, outline, "T********"):  # through the inside, not along an edge
                return -_depth(line, outline)
            d = float(outline.distance(line))
        else:
            assert isinstance(seg, Arc)
            pts = np.vstack([seg.sample(_ARC_SAG_M), [seg.end]])
            inside = shapely.contains_xy(outline, pts[:, 0], pts[:, 1])
            if inside.any():
                depth = shapely.distance(outline.exterior, shapely.points(pts[inside]))
                if float(depth.max()) > 1e-9:
                    return -float(depth.max())
            d = min(arc_segment_distance(seg, a, b) for a, b in edges)
            if arc_slack_m and outline.distance(shapely.Point(seg.center)) >= seg.radius_m:
                d -= arc_slack_m  # the outline is beyond the arc's circle, where its legs bulge to
        best = min(best, d)
    return best


def _depth(line: LineString, outline: Polygon) -> float:
    inside = shapely.segmentize(shapely.intersection(line, outline), 0.25)  # for the message only
    pts = shapely.points(shapely.get_coordinates(inside))
    return max(float(shapely.distance(outline.exterior, pts).max()) if len(pts) else 0.0, 1e-6)
