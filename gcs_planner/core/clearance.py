"""Safety checks on analytic paths: clearance from zones and containment in the flight area."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.prepared import prep

from .obstacles import Zone
from .outline_distance import ARC_BULGE_M, outline_clearance
from .segments import Arc, Line, Segment, bounds, line_distances, sample_path

__all__ = ["ClearanceChecker", "Violation"]

# Arcs are sampled this finely for the containment test; the area is shrunk by the same amount,
# so a bulge between samples cannot poke outside unnoticed.
_CONTAIN_TOL_M = 0.01
# a zone is passed over when a lower bound of its distance clears it by this much more (far above
# the rounding of either figure): only zones that cannot be violated are skipped
_BOUND_SLACK_M = 1e-7


def _lower_bound(segments: Sequence[Segment], points: np.ndarray) -> np.ndarray:
    """A lower bound of each point's distance to ``segments``, in bulk: exact to the lines, and to
    each arc's whole circle."""
    lines = np.array([(*s.start, *s.end) for s in segments if isinstance(s, Line)], dtype=float).reshape(-1, 4)
    arcs = np.array([(*s.center, s.radius_m) for s in segments if isinstance(s, Arc)], dtype=float).reshape(-1, 3)
    px, py = points[:, 0:1], points[:, 1:2]
    best = np.full(len(points), np.inf)
    if len(lines):
        best = np.minimum(best, line_distances(lines, points).min(axis=1))
    if len(arcs):
        cx, cy, r = arcs.T
        best = np.minimum(best, np.abs(np.hypot(px - cx, py - cy) - r).min(axis=1))
    return best


def _prepared(poly: Polygon) -> Polygon:
    shapely.prepare(poly)
    return poly


@dataclass(frozen=True, slots=True)
class Violation:
    """Why a path is unsafe: the zone it enters (by index) or the flight area it leaves (None)."""

    zone_index: int | None
    clearance_m: float


class ClearanceChecker:
    """Checks paths against every zone (distance >= zone radius, or outside a polygon zone's
    outline) and the flight-area polygon."""

    def __init__(self, zones: Sequence[Zone], flight_area: Polygon, tol_m: float = 1e-9) -> None:
        self.zones = list(zones)
        self._centers = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
        self._radii = np.array([z.radius_m for z in zones], dtype=float)
        self._max_r = float(self._radii.max()) if len(zones) else 0.0
        self._outlines = [None if z.outline is None else _prepared(Polygon(z.outline)) for z in zones]
        shrunk = flight_area.buffer(-_CONTAIN_TOL_M)
        self._area = prep(shrunk)
        self._shrunk = shrunk
        self._tol = tol_m

    def zone_violation(self, segments: Sequence[Segment], skip: int | None = None) -> Violation | None:
        """The first zone (other than index ``skip``) that ``segments`` come closer to than its radius."""
        if not self.zones or not segments:
            return None
        x0, y0, x1, y1 = bounds(segments)
        m = self._max_r
        cx, cy = self._centers[:, 0], self._centers[:, 1]
        near = np.flatnonzero((cx >= x0 - m) & (cx <= x1 + m) & (cy >= y0 - m) & (cy <= y1 + m))
        if len(near) > 1:
            near = near[_lower_bound(segments, self._centers[near]) < self._radii[near] - self._tol + _BOUND_SLACK_M]
        for i in near:
            if i == skip:
                continue
            c = (float(self._centers[i, 0]), float(self._centers[i, 1]))
            dist = min(seg.distance_to(c) for seg in segments)
            if dist >= self._radii[i] - self._tol:
                continue
            outline = self._outlines[i]
            if outline is None:
                return Violation(int(i), dist - float(self._radii[i]))
            # inside the enclosing circle the outline decides; arcs keep room for their densified legs
            clearance = outline_clearance(segments, outline, ARC_BULGE_M)
            if clearance < -self._tol:
                return Violation(int(i), clearance)
        return None

    def may_meet_zones(self, segments: Sequence[Segment]) -> np.ndarray:
        """Whether each of ``segments`` (on its own) has a zone near enough for ``zone_violation``
        to look at it (a centre within its box grown by the largest radius): one tree query for
        them all; the others meet no zone."""
        out = np.zeros(len(segments), dtype=bool)
        if not self.zones or not segments:
            return out
        m = self._max_r
        box_of = np.array([bounds([seg]) for seg in segments]) + np.array([-m, -m, m, m])
        tree = shapely.STRtree(shapely.points(self._centers))
        out[tree.query(shapely.box(*box_of.T), predicate="intersects")[0]] = True
        return out

    def pieces_leaving_area(self, segments: Sequence[Segment]) -> list[int]:
        """Indices of the ``segments`` (each on its own) that ``leaves_area``: the bounding boxes
        all tested in one call, the exact test only for the few not wholly inside."""
        if not segments:
            return []
        boxes = shapely.box(*np.array([bounds([seg]) for seg in segments]).T)
        shapely.prepare(self._shrunk)
        unsure = np.flatnonzero(~shapely.contains(self._shrunk, boxes))
        return [i for i in map(int, unsure) if self.leaves_area([segments[i]])]

    def leaves_area(self, segments: Sequence[Segment]) -> bool:
        """True when any part of ``segments`` is outside the flight area."""
        if not segments:
            return False
        if self._area.contains(shapely.box(*bounds(segments))):  # (shapely's own, not the class's: quicker)
            return False  # the whole bounding box is inside: no need to look closer
        line = LineString(sample_path(segments, _CONTAIN_TOL_M))
        return not self._area.contains(line)
