"""The automatic pass angle: the direction whose passes fly the field fastest, estimated in bulk."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from .dubins import dubins_shortest
from .passes import inset_span, line_offsets, pass_axes
from .turns import turn_speed_radius
from .vehicle import VehicleLimits

__all__ = ["AngleEstimate", "AngleChoice", "estimate_angle", "choose_pass_angle", "turn_time_s", "DEFAULT_ANGLE_DEG"]

DEFAULT_ANGLE_DEG = 90.0  # the mission file's default pass angle (north-south passes)
SWEEP_STEP_DEG = 1.0
REFINE_STEP_DEG = 0.1
_TIE = 1e-9  # relative: estimates this close are equal, the earlier candidate (default, edges) wins


@dataclass(frozen=True, slots=True)
class AngleEstimate:
    """What the passes at one angle cost, from the field's outline alone (no detours planned).

    ``passes``: pass pieces (a line the field cuts in two gives two); ``turns``: connections
    between them, each costing one turn; ``time_s``: passes and gaps at cruise speed, every turn at
    its fastest way (see ``turn_time_s``), plus the along-track offset of each turn's two ends.
    """

    angle_deg: float
    passes: int
    turns: int
    pass_length_m: float
    offset_length_m: float  # along-track shifts between neighbouring pass ends, flown in the turns
    time_s: float


@dataclass(frozen=True, slots=True)
class AngleChoice:
    """The angle ``pass_angle_deg = "auto"`` chose, and the estimate at the default for comparison."""

    chosen: AngleEstimate
    default: AngleEstimate
    candidates: int

    @property
    def angle_deg(self) -> float:
        return self.chosen.angle_deg


def turn_time_s(limits: VehicleLimits, spacing_m: float) -> float:
    """Time of one turn between neighbouring lines ``spacing_m`` apart, the faster of a cruise-speed
    Dubins U-turn (a bulb where the lines are closer than 2 r_z) and a slowed semicircle."""
    v, rz = limits.speed_m_s, limits.turn_radius_m
    start, goal = (0.0, 0.0, 0.0), (0.0, spacing_m, math.pi)
    best = dubins_shortest(start, goal, rz).length_m / v
    speed, radius = turn_speed_radius(limits, spacing_m, True)
    if radius < rz:
        slow = dubins_shortest(start, goal, radius).length_m / speed
        best = min(best, slow + 2.0 * limits.speed_change_loss_s(v, speed))
    return best


def _edges(region: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Every boundary edge of ``region`` as start and end points, (E, 2) each."""
    rings = [np.asarray(region.exterior.coords)] + [np.asarray(r.coords) for r in region.interiors]
    return np.concatenate([r[:-1] for r in rings]), np.concatenate([r[1:] for r in rings])


def estimate_angle(
    region: Polygon,
    angle_deg: float,
    swath_width_m: float,
    spacing_m: float,
    edge_inset_m: float,
    limits: VehicleLimits,
    turn_s: float | None = None,
) -> AngleEstimate:
    """The estimated flight time of the passes over ``region`` at ``angle_deg`` (counter-clockwise from east).

    The lines are those ``generate_passes`` draws; their pieces come from every boundary edge's
    crossing with every line at once (an (edges, lines) array), not from clipping line by line.
    """
    a, b = _edges(region)
    return _estimate(a, b, angle_deg, swath_width_m, spacing_m, edge_inset_m, limits, turn_s)


def _estimate(
    a: np.ndarray,
    b: np.ndarray,
    angle_deg: float,
    swath_width_m: float,
    spacing_m: float,
    edge_inset_m: float,
    limits: VehicleLimits,
    turn_s: float | None,
) -> AngleEstimate:
    u, left = pass_axes(math.radians(angle_deg))
    n = np.array((-left[0], -left[1]))
    ta, tb, sa, sb = a @ n, b @ n, a @ np.asarray(u), b @ np.asarray(u)
    lateral = np.concatenate((ta, tb))
    lines = np.asarray(
        line_offsets(*inset_span(float(lateral.min()), float(lateral.max()), swath_width_m, spacing_m, edge_inset_m))
    )
    t = lines[None, :]
    cross = (ta[:, None] <= t) != (tb[:, None] <= t)  # half-open: a vertex on a line counts once
    dt = np.where(cross, (tb - ta)[:, None], 1.0)
    s = np.where(cross, sa[:, None] + (t - ta[:, None]) * ((sb - sa)[:, None] / dt), np.inf)
    s = np.sort(s, axis=0)
    counts = cross.sum(axis=0)
    keep = counts >= 2
    s, counts = s[:, keep], counts[keep]
    finite = np.where(np.isfinite(s), s, 0.0)
    sign = np.where(np.arange(len(s))[:, None] % 2 == 1, 1.0, -1.0)  # +exit -entry along each line
    pass_len = float((sign * finite).sum())
    pieces = int(counts.sum() // 2)
    lo = finite[0]
    hi = finite[counts - 1, np.arange(len(counts))]
    gaps = float((hi - lo).sum()) - pass_len  # the stretches between a line's pieces
    # boustrophedon: line j ends at hi when j is even (flown along u), at lo when odd
    ends = np.where(np.arange(len(counts) - 1) % 2 == 0, np.abs(np.diff(hi)), np.abs(np.diff(lo)))
    offset = float(ends.sum())
    turns = max(0, pieces - 1)
    v = limits.speed_m_s
    per_turn = turn_time_s(limits, spacing_m) if turn_s is None else turn_s
    time = (pass_len + gaps + offset) / v + turns * per_turn
    return AngleEstimate(angle_deg, pieces, turns, pass_len, offset, time)


def _candidates(region: Polygon, default_deg: float) -> list[float]:
    """The default, the field's edge directions, then a sweep: each angle once, in [0, 180)."""
    a, b = _edges(region)
    d = b - a
    long = np.hypot(d[:, 0], d[:, 1]) > 1e-9
    edges = np.degrees(np.arctan2(d[long, 1], d[long, 0])) % 180.0
    order = np.argsort(-np.hypot(d[long, 0], d[long, 1]), kind="stable")  # longest edge first
    sweep = np.arange(0.0, 180.0, SWEEP_STEP_DEG)
    return _unique([default_deg % 180.0, *edges[order].tolist(), *sweep.tolist()])


def _unique(angles: Iterable[float]) -> list[float]:
    out: list[float] = []
    for x in angles:
        x = 0.0 if abs(x - 180.0) < 1e-9 else float(x)
        if all(abs(x - y) > 1e-9 for y in out):
            out.append(x)
    return out


def choose_pass_angle(
    region: Polygon,
    swath_width_m: float,
    spacing_m: float,
    edge_inset_m: float,
    limits: VehicleLimits,
    default_deg: float = DEFAULT_ANGLE_DEG,
) -> AngleChoice:
    """The pass angle with the least estimated flight time over ``region``.

    Candidates: the default, every edge direction of the field, a 1 degree sweep, then a 0.1
    degree refinement round the best of those. Ties go to the earlier candidate (the default,
    then the longest edge), so a field already flown best at the default keeps it.

    >>> from shapely.geometry import box
    >>> lim = VehicleLimits.from_cruise(4.0, 2.0)
    >>> choose_pass_angle(box(0, 0, 200, 40), 4.0, 4.0, 2.0, lim).angle_deg  # long passes east-west
    0.0
    """
    a, b = _edges(region)
    turn_s = turn_time_s(limits, spacing_m)

    def est(x: float) -> AngleEstimate:
        return _estimate(a, b, x, swath_width_m, spacing_m, edge_inset_m, limits, turn_s)

    cands = _candidates(region, default_deg)
    found = [est(x) for x in cands]
    best = _first_least(found)
    fine = [best.angle_deg + k * REFINE_STEP_DEG for k in range(-9, 10) if k != 0]
    fine = [x % 180.0 for x in fine if all(abs(x % 180.0 - c) > 1e-9 for c in cands)]
    found += [est(x) for x in fine]
    return AngleChoice(_first_least(found), found[0], len(found))


def _first_least(found: list[AngleEstimate]) -> AngleEstimate:
    least = min(e.time_s for e in found)
    return next(e for e in found if e.time_s <= least * (1.0 + _TIE))
