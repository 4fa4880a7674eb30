"""Safety checks on analytic paths: clearance from zones and containment in the flight area."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon, box
from shapely.prepared import prep

from .obstacles import Zone
from .segments import Segment, bounds, sample_path

__all__ = ["ClearanceChecker", "Violation"]

# Arcs are sampled this finely for the containment test; the area is shrunk by the same amount,
# so a bulge between samples cannot poke outside unnoticed.
_CONTAIN_TOL_M = 0.01


@dataclass(frozen=True, slots=True)
class Violation:
    """Why a path is unsafe: the zone it enters (by index) or the flight area it leaves (None)."""

    zone_index: int | None
    clearance_m: float


class ClearanceChecker:
    """Checks paths against every zone (distance >= zone radius) and the flight-area polygon."""

    def __init__(self, zones: Sequence[Zone], flight_area: Polygon, tol_m: float = 1e-9) -> None:
        self.zones = list(zones)
        self._centers = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
        self._radii = np.array([z.radius_m for z in zones], dtype=float)
        self._max_r = float(self._radii.max()) if len(zones) else 0.0
        self._area = prep(flight_area.buffer(-_CONTAIN_TOL_M))
        self._tol = tol_m

    def zone_violation(self, segments: Sequence[Segment], skip: int | None = None) -> Violation | None:
        """The first zone (other than index ``skip``) that ``segments`` come closer to than its radius."""
        if not self.zones or not segments:
            return None
        x0, y0, x1, y1 = bounds(segments)
        m = self._max_r
        cx, cy = self._centers[:, 0], self._centers[:, 1]
        near = np.flatnonzero((cx >= x0 - m) & (cx <= x1 + m) & (cy >= y0 - m) & (cy <= y1 + m))
        for i in near:
            if i == skip:
                continue
            c = (float(self._centers[i, 0]), float(self._centers[i, 1]))
            dist = min(seg.distance_to(c) for seg in segments)
            if dist < self._radii[i] - self._tol:
                return Violation(int(i), dist - float(self._radii[i]))
        return None

    def leaves_area(self, segments: Sequence[Segment]) -> bool:
        """True when any part of ``segments`` is outside the flight area."""
        if not segments:
            return False
        if self._area.contains(box(*bounds(segments))):
            return False  # the whole bounding box is inside: no need to look closer
        line = LineString(sample_path(segments, _CONTAIN_TOL_M))
        return not self._area.contains(line)
