"""Arcs as waypoints an autopilot can fly: a polygon circumscribing the arc.

An autopilot flies straight legs between waypoints. Legs of a polygon *inscribed* in an arc (its
chords) cut inside the arc, and so into a zone the arc hugs. The legs of the *circumscribed*
polygon are tangent to the arc's circle, so they never come closer to its centre than the arc,
and at the arc's ends they lie on the arc's own tangent. The price is a deviation outwards,
R / cos(d / 2) - R at the polygon's corners for an angular step d, towards whatever lies outside
the arc (a zone an entry, exit or valley turn passes close by). So the polygon also touches the
arc where such a zone comes closest (``touch_angles_rad``): there its leg lies on the arc's
tangent, beyond which the zone is, and the zone curves away from the arc faster than the
polygon's corners stray from it.

An autopilot also rounds every waypoint corner towards its inside (ArduCopter starts the rounding
before the leg's tangent point and flies a few centimetres inside a circumscribed arc): the
mission file's corner allowance grows every zone by that much, so the planner keeps room for it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..core.segments import Arc, Segment, distances

__all__ = ["arc_waypoints", "polyline_deviation"]


def _step(radius_m: float, chord_tol_m: float, min_spacing_m: float) -> float:
    """Angular step: deviation R / cos(d / 2) - R <= tol, legs 2 R tan(d / 2) >= min spacing."""
    by_tol = 2.0 * math.acos(radius_m / (radius_m + chord_tol_m))
    by_spacing = 2.0 * math.atan(min_spacing_m / (2.0 * radius_m)) if min_spacing_m > 0 else 0.0
    return max(by_tol, by_spacing)


def arc_waypoints(
    arc: Arc, chord_tol_m: float, min_spacing_m: float = 0.0, touch_angles_rad: Sequence[float] = ()
) -> list[tuple[float, float]]:
    """The waypoints after the arc's start: the circumscribed polygon's corners, then the arc's end.

    Within ``chord_tol_m`` of the arc unless ``min_spacing_m`` forces fewer, longer legs. The
    polygon also touches the arc at each of ``touch_angles_rad`` (angles on the arc's circle)
    inside the arc, which are waypoints too.
    """
    if chord_tol_m <= 0:
        raise ValueError(f"chord_tol_m must be > 0, got {chord_tol_m!r}")
    if arc.length_m < min_spacing_m:
        return [arc.end]  # too short for a corner: its chord strays at most L^2 / 8R inside
    sweep = abs(arc.sweep_rad)
    # the touch points as distances along the arc (as angles from its start, in its direction)
    cuts = sorted(
        a
        for a in (((t - arc.start_angle_rad) * arc.turn_sign) % (2.0 * math.pi) for t in touch_angles_rad)
        if 1e-6 < a * arc.radius_m and (sweep - a) * arc.radius_m > 1e-6
    )
    step = _step(arc.radius_m, chord_tol_m, min_spacing_m)
    out: list[tuple[float, float]] = []
    for lo, hi in zip([0.0, *cuts], [*cuts, sweep]):
        n = max(1, math.ceil((hi - lo) / step - 1e-9))
        d = (hi - lo) / n
        corner_r = arc.radius_m / math.cos(d / 2.0)
        for k in range(n):
            a = arc.start_angle_rad + arc.turn_sign * (lo + d * (k + 0.5))
            out.append((arc.center[0] + corner_r * math.cos(a), arc.center[1] + corner_r * math.sin(a)))
        out.append(arc.point_at_angle(arc.start_angle_rad + arc.turn_sign * hi))
    out[-1] = arc.end
    return out


def touch_angles(
    arcs: Sequence[Arc], centers: np.ndarray, radii: np.ndarray, pairs: tuple[np.ndarray, np.ndarray], reach_m: float
) -> list[list[float]]:
    """For each arc, the angles (on its circle) where zones outside it, within ``reach_m`` of the
    arc, come closest.

    ``centers`` (N, 2) and ``radii`` (N,) are the zones; ``pairs`` (arc indices, zone indices) the
    arc-zone pairs that may come that close, sorted by arc, then zone. The distance to each arc's
    whole circle, a lower bound of the distance to the arc, sets the few pairs aside that need
    the exact test, for all pairs at once.
    """
    out: list[list[float]] = [[] for _ in arcs]
    arc_i, zone_i = pairs
    if not len(arc_i):
        return out
    centre = np.array([a.center for a in arcs], dtype=float)[arc_i]
    arc_radius = np.array([a.radius_m for a in arcs])[arc_i]
    d = np.hypot(centers[zone_i, 0] - centre[:, 0], centers[zone_i, 1] - centre[:, 1])
    close = np.flatnonzero(np.abs(d - arc_radius) - radii[zone_i] <= reach_m)
    for i, k in zip(arc_i[close].tolist(), zone_i[close].tolist()):
        arc = arcs[i]
        c, r = (float(centers[k, 0]), float(centers[k, 1])), float(radii[k])
        if arc.distance_to(c) - r > reach_m:
            continue
        dx, dy = c[0] - arc.center[0], c[1] - arc.center[1]
        if math.hypot(dx, dy) + r > arc.radius_m + 1e-9:  # some of the zone is outside the circle
            out[i].append(math.atan2(dy, dx))
    return out


_CELLS = 1 << 20  # point-segment distances taken at once (memory: a few of these arrays of floats)


def polyline_deviation(segments: Sequence[Segment], points: np.ndarray) -> float:
    """Largest distance from a polyline through ``points`` to the analytic ``segments`` (m).

    Measured at the polyline's corners and along each leg at 1 cm steps, against the nearest of
    the segments: how far the flown legs stray from the planned arcs. The samples are made and
    measured a block at a time, so memory stays bounded however long the route.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    a, d = pts[:-1], pts[1:] - pts[:-1]
    counts = np.maximum(2, (np.hypot(*d.T) / 0.01).astype(int) + 1)
    ends = np.cumsum(counts)
    block = max(1, _CELLS // max(1, len(segments)))
    worst = 0.0
    for k0 in range(0, int(ends[-1]), block):
        k = np.arange(k0, min(k0 + block, int(ends[-1])))
        leg = np.searchsorted(ends, k, side="right")
        t = (k - (ends[leg] - counts[leg])) / (counts[leg] - 1)
        worst = max(worst, float(distances(segments, a[leg] + t[:, None] * d[leg]).min(axis=1).max()))
    return worst
