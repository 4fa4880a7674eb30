"""Shared contract checkers, run against every strategy's output."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from gcs_planner.core.obstacles import Zone
from gcs_planner.core.segments import Arc, Segment


def assert_path_clears_zones(path_xy: Sequence[Sequence[float]], zones: Iterable[Zone], tol: float = 1e-6) -> None:
    """Every sampled point is at least a zone radius (minus ``tol``) from every zone centre; for a
    polygon zone, no sampled point is inside its outline (by more than ``tol``)."""
    pts = np.asarray(path_xy, dtype=float)
    for z in zones:
        if z.outline is not None:
            inside = shapely.contains_xy(Polygon(z.outline).buffer(-tol), pts[:, 0], pts[:, 1])
            assert not inside.any(), f"path enters polygon zone {z.name} at {pts[inside][0].tolist()}"
            continue
        d = np.hypot(pts[:, 0] - z.center[0], pts[:, 1] - z.center[1]).min()
        assert d >= z.radius_m - tol, f"path enters zone {z.name}: {d:.6f} < {z.radius_m}"


def assert_inside(path_xy: Sequence[Sequence[float]], area: Polygon, tol: float = 1e-6) -> None:
    """The sampled path stays inside ``area`` (within ``tol``)."""
    assert area.buffer(tol).contains(LineString(path_xy)), "path leaves the flight area"


def assert_tangent_continuous(segments: Sequence[Segment], tol_rad: float = 1e-6, tol_m: float = 1e-6) -> None:
    """Consecutive segments meet (position) and share their heading."""
    for a, b in zip(segments, segments[1:]):
        assert math.dist(a.end, b.start) < tol_m, f"gap {math.dist(a.end, b.start)} between {a} and {b}"
        jump = abs(math.remainder(a.end_heading_rad - b.start_heading_rad, 2 * math.pi))
        assert jump < tol_rad, f"heading jump {jump} rad between {a} and {b}"


def assert_turn_radius(segments: Sequence[Segment], min_radius_m: float, tol: float = 1e-9) -> None:
    """No arc is tighter than ``min_radius_m``."""
    for seg in segments:
        if isinstance(seg, Arc):
            assert seg.radius_m >= min_radius_m - tol, f"arc radius {seg.radius_m} < {min_radius_m}"


def assert_planned_safely_or_refused_cleanly(out: Any) -> None:
    """A safety-corpus outcome: no violation; a refusal is one line; a plan keeps out of every zone
    (legs within the 2 cm the validator allows for degE7 rounding)."""
    assert out.status != "violation", (
        f"seed {out.seed} ({out.kind}, {out.layout}): route {out.route_clearance_m:.3f} m, legs "
        f"{out.leg_clearance_m:.3f} m from a zone edge; {out.detail}"
    )
    if out.status == "refused":
        assert "\n" not in out.detail and out.detail
    else:
        assert out.route_clearance_m >= -1e-6 and out.leg_clearance_m >= -0.02
