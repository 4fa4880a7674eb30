"""Detours around obstacles that interact along one pass: one curvature-bounded path per side choice.

In a pass's local frame (s along travel, t to the left, the pass on t = 0). A side choice gives a
chain of circles: an r_z entry turn tangent to the pass, each zone's hugged circle (the zone or its
small-obstacle model) travelled round on its side, and an r_z exit turn. Between two zones the
path returns to the pass when there is room; otherwise it dips between same-side zones on an r_z
arc touching both (or bridges them with their common tangent when no such arc exists), and
weaves between opposite-side zones on their crossing tangent. With one zone this is exactly the
paper's improved detour. A zone hidden behind a same-side neighbour (its extreme point inside
the neighbour) is not touched by the path and leaves the chain; the caller's clearance check
still covers it. When no such chain fits a side choice, the taut string round the zones on those
sides (the traditional construction) over the cluster's stretch is used instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .obstacles import hugged_circle
from .segments import Line, Segment
from .traditional import DirectedCircle, arc_between, tangent_points, taut_path

__all__ = ["Blocker", "cluster_path", "interaction_interval"]


@dataclass(frozen=True, slots=True)
class Blocker:
    """A zone crossing the pass: centre (s, t) and zone radius, all in metres."""

    s_m: float
    t_m: float
    radius_m: float


def interaction_interval(b: Blocker, turn_radius_m: float) -> tuple[float, float]:
    """The stretch of the pass that a detour round ``b`` (either side) or ``b`` itself can occupy."""
    reach = 0.0
    for side in (1, -1):
        tc, rho = hugged_circle(b.t_m, b.radius_m, side, turn_radius_m)
        big = rho + turn_radius_m
        h = turn_radius_m - side * tc
        reach = max(reach, math.sqrt(max(0.0, big * big - h * h)), rho)
    return b.s_m - reach, b.s_m + reach


def _touch_point(a: DirectedCircle, b: DirectedCircle) -> tuple[float, float]:
    dx, dy = b.center[0] - a.center[0], b.center[1] - a.center[1]
    k = a.radius_m / math.hypot(dx, dy)
    return a.center[0] + k * dx, a.center[1] + k * dy


def _line_turn(hug: DirectedCircle, side: int, rz: float, after: bool) -> DirectedCircle | None:
    """The r_z turn tangent to the pass (on ``side``) that touches ``hug``, before it or after it."""
    big = hug.radius_m + rz
    h = side * rz - hug.center[1]
    if abs(h) > big:
        return None
    ds = math.sqrt(big * big - h * h)
    return DirectedCircle((hug.center[0] + (ds if after else -ds), side * rz), rz, side)


def _valley_circle(a: DirectedCircle, b: DirectedCircle, side: int, rz: float) -> DirectedCircle | None:
    """The r_z circle touching both same-side hugged circles in the notch between them, if any.

    Of the two circles touching both, it is the one on the path's side of the line from ``a`` to
    ``b`` (to its left for a left detour, which travels round them clockwise).
    """
    ra, rb = a.radius_m + rz, b.radius_m + rz
    dx, dy = b.center[0] - a.center[0], b.center[1] - a.center[1]
    dist = math.hypot(dx, dy)
    if dist < 1e-12 or dist > ra + rb or dist < abs(ra - rb):
        return None
    x = (ra * ra - rb * rb + dist * dist) / (2 * dist)
    y = math.sqrt(max(0.0, ra * ra - x * x))
    ex, ey = dx / dist, dy / dist
    c = (a.center[0] + x * ex - side * y * ey, a.center[1] + x * ey + side * y * ex)
    return DirectedCircle(c, rz, side)


def _drop_variants(hugs: Sequence[DirectedCircle], sides: Sequence[int]) -> list[set[int]]:
    """Which zones to leave out of the chain, in the order to try: none; the buried ones; then,
    one more at a time, those reaching least far out on their side (the likeliest to be passed
    anyway when the path goes round their neighbours)."""
    variants: list[set[int]] = [set()]
    buried = _buried(hugs, sides)
    if buried:
        variants.append(buried)
    by_reach = sorted(range(len(hugs)), key=lambda j: sides[j] * hugs[j].center[1] + hugs[j].radius_m)
    dropped: set[int] = set()
    for j in by_reach[:-1]:
        dropped = dropped | {j}
        if dropped not in variants:
            variants.append(set(dropped))
    return variants


def _buried(hugs: Sequence[DirectedCircle], sides: Sequence[int]) -> set[int]:
    """Zones whose extreme point on their side lies inside a same-side neighbour: the path never
    touches them (it passes round the neighbour), so they leave the chain."""
    out = set()
    for j, (h, side) in enumerate(zip(hugs, sides)):
        tip = (h.center[0], h.center[1] + side * h.radius_m)
        for k, (g, other) in enumerate(zip(hugs, sides)):
            if k != j and other == side and k not in out:
                if math.hypot(tip[0] - g.center[0], tip[1] - g.center[1]) < g.radius_m - 1e-9:
                    out.add(j)
                    break
    return out


@dataclass(frozen=True, slots=True)
class _OnPass:
    """The path meets the pass line here (s, 0)."""

    point: tuple[float, float]


@dataclass(frozen=True, slots=True)
class _Round:
    """The path travels round ``circle``; ``turn`` marks an r_z turn (not a zone's circle)."""

    circle: DirectedCircle
    turn: bool


class _Tangent:
    """The two circles either side are joined by their straight tangent (not by contact)."""


_Item = _OnPass | _Round | _Tangent


def cluster_path(blockers: Sequence[Blocker], sides: Sequence[int], turn_radius_m: float) -> list[Segment] | None:
    """The detour round ``blockers`` (in s order) on ``sides`` (+1 left, -1 right), or None if none fits.

    The path leaves and rejoins the pass on t = 0 heading along +s. Curvature never exceeds
    1 / r_z; clearance from other zones and the flight area is the caller's check.
    """
    rz = turn_radius_m
    hugs = []
    for b, side in zip(blockers, sides):
        tc, rho = hugged_circle(b.t_m, b.radius_m, side, rz)
        hugs.append(DirectedCircle((b.s_m, tc), rho, -side))
    for drop in _drop_variants(hugs, sides):
        segs = _chain_path(
            [h for j, h in enumerate(hugs) if j not in drop], [sd for j, sd in enumerate(sides) if j not in drop], rz
        )
        if segs is not None and all(_clears(segs, b) for b in blockers):
            return segs
    return _taut_fallback(blockers, sides, rz)


def _taut_fallback(blockers: Sequence[Blocker], sides: Sequence[int], rz: float) -> list[Segment] | None:
    """When no hugging chain fits, the taut string round the zones on these sides over the
    cluster's whole stretch (as the traditional path would fly it), if that clears them."""
    spans = [interaction_interval(b, rz) for b in blockers]
    room = 2.0 * rz + max(b.radius_m for b in blockers)  # for the entry and exit turns' tangents
    s0, s1 = min(lo for lo, _ in spans) - room, max(hi for _, hi in spans) + room
    circles = []
    for b, side in zip(blockers, sides):
        tc, rho = hugged_circle(b.t_m, b.radius_m, side, rz)
        circles.append(DirectedCircle((b.s_m - s0, tc), rho, -side))
    segs = taut_path(s1 - s0, circles, rz, sides[0], sides[-1])
    if segs is None:
        return None
    moved = [seg.transformed((s0, 0.0), (1.0, 0.0)) for seg in segs]
    return moved if all(_clears(moved, b) for b in blockers) else None


def _clears(segs: Sequence[Segment], b: Blocker) -> bool:
    return min(seg.distance_to((b.s_m, b.t_m)) for seg in segs) >= b.radius_m - 1e-9


def _chain_path(hugs: list[DirectedCircle], sides: list[int], rz: float) -> list[Segment] | None:
    first = _line_turn(hugs[0], sides[0], rz, after=False)
    last = _line_turn(hugs[-1], sides[-1], rz, after=True)
    if first is None or last is None:
        return None
    items: list[_Item] = [_OnPass((first.center[0], 0.0)), _Round(first, True), _Round(hugs[0], False)]
    for i in range(len(hugs) - 1):
        a, b, sa, sb = hugs[i], hugs[i + 1], sides[i], sides[i + 1]
        out_turn, in_turn = _line_turn(a, sa, rz, after=True), _line_turn(b, sb, rz, after=False)
        if out_turn is not None and in_turn is not None and out_turn.center[0] <= in_turn.center[0] + 1e-9:
            # room to return to the pass between the two: two separate detours
            items += [_Round(out_turn, True), _OnPass((out_turn.center[0], 0.0))]
            items += [_OnPass((in_turn.center[0], 0.0)), _Round(in_turn, True), _Round(b, False)]
            continue
        valley = _valley_circle(a, b, sa, rz) if sa == sb else None
        if valley is not None:
            items += [_Round(valley, True), _Round(b, False)]
        else:
            items += [_Tangent(), _Round(b, False)]
    items += [_Round(last, True), _OnPass((last.center[0], 0.0))]
    return _realise(items)


def _realise(items: list[_Item]) -> list[Segment] | None:
    """Turn a chain into segments; None when it is inconsistent (folds back, loops, no tangent)."""
    entry: dict[int, tuple[float, float]] = {}
    leave: dict[int, tuple[float, float]] = {}
    straight: dict[int, tuple[tuple[float, float], tuple[float, float]]] = {}  # after item k
    for k in range(len(items) - 1):
        a, b = items[k], items[k + 1]
        if isinstance(a, _OnPass) and isinstance(b, _OnPass):
            straight[k] = (a.point, b.point)
        elif isinstance(a, _OnPass) and isinstance(b, _Round):
            entry[k + 1] = a.point
        elif isinstance(a, _Round) and isinstance(b, _OnPass):
            leave[k] = b.point
        elif isinstance(a, _Round) and isinstance(b, _Round):
            leave[k] = entry[k + 1] = _touch_point(a.circle, b.circle)
        elif isinstance(a, _Round) and isinstance(b, _Tangent):
            c = items[k + 2]
            assert isinstance(c, _Round)
            t = tangent_points(a.circle, c.circle)
            if t is None:
                return None
            leave[k], entry[k + 2] = t
            straight[k] = t
    segments: list[Segment] = []
    turning = 0.0
    for k, item in enumerate(items):
        if isinstance(item, _Round):
            arc = arc_between(item.circle, entry[k], leave[k])
            if arc is not None:
                if item.turn and abs(arc.sweep_rad) > math.pi + 1e-9:
                    return None  # an r_z turn of more than half a circle: the chain folds back
                segments.append(arc)
                turning += arc.sweep_rad
        if k in straight:
            p, q = straight[k]
            if math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-12:
                segments.append(Line(p, q))
    if abs(turning) > 1e-6:
        return None  # the chain loops round a circle: no sensible path for this side choice
    for prev, nxt in zip(segments, segments[1:]):
        if math.hypot(prev.end[0] - nxt.start[0], prev.end[1] - nxt.start[1]) > 1e-7:
            return None
    return segments
