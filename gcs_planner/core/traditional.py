"""The traditional Dubins baseline (paper Fig. 2 / 10): the shortest curvature-bounded path along a pass.

A taut string from the pass start to its end, heading along the pass at both ends, wrapped around
the blocking zones: an r_z turn off the start, tangent lines, arcs on each zone (or on its
small-obstacle model circle when the zone is tighter than r_z), and an r_z turn onto the end.
Frame: the pass's local (s, t), the pass on t = 0 from s = 0 to s = length.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .obstacles import hugged_circle
from .segments import Arc, Line, Segment

__all__ = ["DirectedCircle", "tangent_points", "arc_between", "taut_path", "shortest_taut_path"]

_TAU = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class DirectedCircle:
    """A circle travelled counter-clockwise (``turn`` = +1) or clockwise (-1)."""

    center: tuple[float, float]
    radius_m: float
    turn: int


def tangent_points(a: DirectedCircle, b: DirectedCircle) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The line leaving ``a`` and joining ``b``, both in their direction of travel; None if none exists."""
    dx, dy = b.center[0] - a.center[0], b.center[1] - a.center[1]
    dist = math.hypot(dx, dy)
    q = b.radius_m * b.turn - a.radius_m * a.turn
    if dist < 1e-12 or abs(q) > dist:
        return None
    psi = math.atan2(dy, dx) - math.asin(q / dist)
    rx, ry = math.sin(psi), -math.cos(psi)  # direction of travel rotated -90 degrees
    p = (a.center[0] + a.radius_m * a.turn * rx, a.center[1] + a.radius_m * a.turn * ry)
    r = (b.center[0] + b.radius_m * b.turn * rx, b.center[1] + b.radius_m * b.turn * ry)
    return p, r


def arc_between(c: DirectedCircle, p: tuple[float, float], q: tuple[float, float]) -> Arc | None:
    """The arc of ``c`` from ``p`` to ``q`` in its direction of travel; None when they coincide."""
    a0 = math.atan2(p[1] - c.center[1], p[0] - c.center[0])
    a1 = math.atan2(q[1] - c.center[1], q[0] - c.center[0])
    sweep = math.fmod(c.turn * (a1 - a0), _TAU)
    if sweep < 0.0:
        sweep += _TAU
    if sweep > _TAU - 1e-9 or sweep < 1e-12:
        return None
    return Arc(c.center, c.radius_m, a0, c.turn * sweep)


def taut_path(
    length_m: float, circles: Sequence[DirectedCircle], turn_radius_m: float, first_side: int, last_side: int
) -> list[Segment] | None:
    """The string from (0, 0) to (length_m, 0) wrapped around ``circles`` in order, or None.

    Circles the string would wrap the wrong way round (more than half a turn) do not touch it and
    are dropped; None when two consecutive circles admit no tangent.
    """
    rz = turn_radius_m
    start = DirectedCircle((0.0, first_side * rz), rz, first_side)
    end = DirectedCircle((length_m, last_side * rz), rz, last_side)
    inner = list(circles)
    while True:
        chain = [start, *inner, end]
        tangents = [tangent_points(a, b) for a, b in itertools.pairwise(chain)]
        if any(t is None for t in tangents):
            return None
        points: list[tuple[float, float]] = [(0.0, 0.0)]
        for t in tangents:
            points += [t[0], t[1]]  # type: ignore[index]
        points.append((length_m, 0.0))
        arcs = [arc_between(c, points[2 * i], points[2 * i + 1]) for i, c in enumerate(chain)]
        wrong = [i for i in range(1, len(chain) - 1) if arcs[i] is not None and abs(arcs[i].sweep_rad) > math.pi + 1e-9]  # type: ignore[union-attr]
        if wrong:
            del inner[wrong[0] - 1]
            continue
        break
    segments: list[Segment] = []
    for i, arc in enumerate(arcs):
        if arc is not None:
            segments.append(arc)
        if i < len(tangents):
            p, q = tangents[i]  # type: ignore[misc]
            if math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-12:
                segments.append(Line(p, q))
    return segments


def shortest_taut_path(
    length_m: float,
    blockers: Sequence[tuple[float, float, float]],
    turn_radius_m: float,
    is_feasible: Callable[[list[Segment]], bool],
    max_exhaustive: int = 12,
) -> tuple[list[Segment], tuple[int, ...]] | None:
    """Shortest feasible taut path over the side choices for ``blockers`` (s, t, radius), in s order.

    Every side combination is tried up to ``max_exhaustive`` blockers; beyond that each blocker
    takes the side its own single-obstacle string prefers (a documented heuristic: this is only
    the comparison baseline). Returns (segments, sides) or None when nothing feasible exists.
    """
    if not blockers:
        return [Line((0.0, 0.0), (length_m, 0.0))], ()

    def build(sides: Sequence[int]) -> list[Segment] | None:
        circles = []
        for (s, t, r), side in zip(blockers, sides):
            tc, rho = hugged_circle(t, r, side, turn_radius_m)
            circles.append(DirectedCircle((s, tc), rho, -side))
        return taut_path(length_m, circles, turn_radius_m, sides[0], sides[-1])

    if len(blockers) <= max_exhaustive:
        choices: Sequence[tuple[int, ...]] = list(itertools.product((1, -1), repeat=len(blockers)))
    else:
        preferred = []
        for s, t, r in blockers:
            lone = shortest_taut_path(length_m, [(s, t, r)], turn_radius_m, lambda _: True)
            preferred.append(lone[1][0] if lone else 1)
        choices = [tuple(preferred)]
    best: tuple[float, list[Segment], tuple[int, ...]] | None = None
    for sides in choices:
        segs = build(sides)
        if segs is None or not is_feasible(segs):
            continue
        length = sum(seg.length_m for seg in segs)
        if best is None or length < best[0] - 1e-12:
            best = (length, segs, tuple(sides))
    return None if best is None else (best[1], best[2])
