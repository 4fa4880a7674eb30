"""Honest area numbers: the field, what the zones keep out, the sprayable target, and coverage of both."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .cells import END_SLACK_M, along_sweep
from .coverage import Coverage, footprints, union_of
from .obstacles import Zone, meets_another, zone_shapes
from .passes import pass_axes
from .segments import Segment

__all__ = ["AreaSummary", "area_summary", "KEPT_OUT_RATIO", "TURN_LOSS_RATIO"]

KEPT_OUT_RATIO = 1.5  # warn when the zones keep out more than this times the obstacles grown by their distances
TURN_LOSS_RATIO = 1.5  # warn when round cut zones more than this times the turn band is left unsprayed


@dataclass(frozen=True, slots=True)
class AreaSummary:
    """Areas in m^2 on the field; percentages of the target and of the whole field.

    ``obstacles_m2``: the obstacles and holes themselves; ``obstacles_grown_m2``: the same grown
    (round) by their safety distance, tracking margin and corner allowance, the least any plan
    must keep out; ``kept_out_m2``: what the planned zones keep out (field less target);
    ``turn_band_m2``: the least the turn radius forces beyond the polygon zones (a band of r_z in
    front of them along the passes, both sides, where passes end at them);
    ``unsprayed_near_cut_m2``: the target left unsprayed within r_z + a swath of those zones.
    """

    field_m2: float
    obstacles_m2: float
    obstacles_grown_m2: float
    kept_out_m2: float
    target_m2: float
    sprayed_m2: float
    coverage_pct: float
    field_coverage_pct: float
    turn_band_m2: float
    unsprayed_near_cut_m2: float

    @property
    def warning(self) -> str | None:
        """Why the kept-out or unsprayed area round the obstacles is suspiciously large, or None.

        Rule: the zones keep out more than ``KEPT_OUT_RATIO`` x the obstacles grown by their
        distances (+ 1 m^2), or more than ``TURN_LOSS_RATIO`` x the turn band (+ 1 m^2) of the
        target round the polygon zones is left unsprayed (e.g. a zone that had to fall back to its
        enclosing circle).
        """
        if self.kept_out_m2 > KEPT_OUT_RATIO * self.obstacles_grown_m2 + 1.0:
            return (
                f"the zones keep {self.kept_out_m2:.0f} m^2 out of the field, "
                f"{self.kept_out_m2 / max(self.obstacles_grown_m2, 1e-9):.1f}x the {self.obstacles_grown_m2:.0f} m^2 "
                "of the obstacles grown by their distances"
            )
        if self.unsprayed_near_cut_m2 > TURN_LOSS_RATIO * self.turn_band_m2 + 1.0:
            return (
                f"{self.unsprayed_near_cut_m2:.0f} m^2 round the polygon obstacles is left unsprayed, "
                f"over {TURN_LOSS_RATIO:g}x the {self.turn_band_m2:.0f} m^2 the turn radius forces"
            )
        return None

    def to_json(self) -> dict[str, float | str | None]:
        return {
            "field_area_m2": self.field_m2,
            "obstacle_area_m2": self.obstacles_m2,
            "obstacle_grown_area_m2": self.obstacles_grown_m2,
            "kept_out_area_m2": self.kept_out_m2,
            "sprayable_target_m2": self.target_m2,
            "sprayed_area_m2": self.sprayed_m2,
            "field_coverage_pct": self.field_coverage_pct,
            "turn_band_area_m2": self.turn_band_m2,
            "unsprayed_near_cut_zones_m2": self.unsprayed_near_cut_m2,
            "area_warning": self.warning,
        }


def area_summary(
    field: Polygon,
    target: BaseGeometry,
    coverage: Coverage,
    obstacles: Sequence[tuple[Polygon, float]],
    zones: Sequence[Zone],
    cut: frozenset[int],
    spraying: Sequence[Segment],
    *,
    pass_angle_rad: float,
    spray_radius_m: float,
    turn_radius_m: float,
) -> AreaSummary:
    """The area lines of one plan.

    ``obstacles``: each obstacle or hole itself with the distance its zone grows it by;
    ``cut``: indices of the polygon zones (outlines); ``spraying``: the spraying pieces.
    """
    field_m2 = float(field.area)
    raw = np.array([p for p, _ in obstacles], dtype=object)
    grown = shapely.buffer(raw, np.array([g for _, g in obstacles], dtype=float), quad_segs=16) if len(raw) else raw
    sprayed = coverage.target_m2 * coverage.coverage_pct / 100.0
    band = near_skip = 0.0
    if cut:
        u, _ = pass_axes(pass_angle_rad)
        shapes = list(zone_shapes([zones[i] for i in sorted(cut)]))
        kept = shapely.union_all(shapes)
        swept = shapely.union_all([along_sweep(s, u, turn_radius_m) for s in shapes])
        band = float(swept.intersection(field).area - kept.intersection(field).area)
        reach = turn_radius_m + END_SLACK_M + 2.0 * spray_radius_m
        region = shapely.intersection(kept.buffer(reach, join_style="mitre"), target)
        near_skip = float(region.area)
        polys = footprints(list(spraying), spray_radius_m)
        if len(polys):
            tree = shapely.STRtree(polys)
            hit = tree.query(region, predicate="intersects")
            if len(hit):
                near_skip = float(shapely.difference(region, union_of(polys[hit])).area)
    return AreaSummary(
        field_m2=field_m2,
        obstacles_m2=_union_area(raw, field),
        obstacles_grown_m2=_union_area(grown, field),
        kept_out_m2=field_m2 - float(coverage.target_m2),
        target_m2=float(coverage.target_m2),
        sprayed_m2=sprayed,
        coverage_pct=coverage.coverage_pct,
        field_coverage_pct=100.0 * sprayed / field_m2 if field_m2 > 0 else 0.0,
        turn_band_m2=band,
        unsprayed_near_cut_m2=near_skip,
    )


def _union_area(polys: np.ndarray, field: Polygon) -> float:
    """Area of the union of ``polys`` on ``field``: a sum where none overlap (a thousand trees in
    bulk), the union of the overlapping ones otherwise."""
    if not len(polys):
        return 0.0
    meets = meets_another(polys)
    touching, alone = np.flatnonzero(meets), np.flatnonzero(~meets)
    total = float(shapely.area(shapely.intersection(polys[alone], field)).sum())
    if len(touching):
        total += float(union_of(polys[touching]).intersection(field).area)
    return total
