"""Dubins paths: the shortest curvature-bounded path between two poses.

The six words LSL, RSR, LSR, RSL, RLR, LRL are solved in the normalised frame of
Shkel & Lumelsky, "Classification of the Dubins set" (Robotics and Autonomous Systems, 2001):
the start at the origin, the goal on the +x axis at distance d = D / r, headings alpha, beta.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from .segments import Arc, Line, Segment

__all__ = ["WORDS", "DubinsPath", "dubins_word", "dubins_shortest", "dubins_all"]

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TAU = 2.0 * math.pi


def _mod2pi(a: float) -> float:
    r = math.fmod(a, _TAU)
    return r + _TAU if r < 0.0 else r


@dataclass(frozen=True, slots=True)
class DubinsPath:
    """A Dubins path: its word, the start pose, the radius and the three normalised lengths."""

    start: tuple[float, float, float]
    radius_m: float
    word: str
    lengths: tuple[float, float, float]  # in radians of turn (arcs) or units of radius (straight)

    @property
    def length_m(self) -> float:
        return self.radius_m * sum(self.lengths)

    def segments(self) -> list[Segment]:
        """The path as analytic arcs and lines (zero-length pieces dropped)."""
        x, y, h = self.start
        r = self.radius_m
        out: list[Segment] = []
        for letter, t in zip(self.word, self.lengths):
            if t <= 1e-12:
                continue
            if letter == "S":
                nx, ny = x + r * t * math.cos(h), y + r * t * math.sin(h)
                out.append(Line((x, y), (nx, ny)))
                x, y = nx, ny
                continue
            sign = 1 if letter == "L" else -1
            cx, cy = x - sign * r * math.sin(h), y + sign * r * math.cos(h)
            arc = Arc((cx, cy), r, math.atan2(y - cy, x - cx), sign * t)
            out.append(arc)
            x, y = arc.end
            h += sign * t
        return out

    def end_pose(self) -> tuple[float, float, float]:
        """Pose reached at the end of the path (heading in radians, not wrapped)."""
        segs = self.segments()
        if not segs:
            return self.start
        last = segs[-1]
        return (last.end[0], last.end[1], last.end_heading_rad)


_Lengths = tuple[float, float, float]
_Trig = tuple[float, float, float, float, float]  # sin alpha, sin beta, cos alpha, cos beta, cos(alpha - beta)


def _lsl(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 < 0:
        return None
    tmp = math.atan2(cb - ca, d + sa - sb)
    return _mod2pi(-alpha + tmp), math.sqrt(p2), _mod2pi(beta - tmp)


def _rsr(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 < 0:
        return None
    tmp = math.atan2(ca - cb, d - sa + sb)
    return _mod2pi(alpha - tmp), math.sqrt(p2), _mod2pi(tmp - beta)


def _lsr(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 < 0:
        return None
    p = math.sqrt(p2)
    tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
    return _mod2pi(-alpha + tmp), p, _mod2pi(-_mod2pi(beta) + tmp)


def _rsl(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
    if p2 < 0:
        return None
    p = math.sqrt(p2)
    tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
    return _mod2pi(alpha - tmp), p, _mod2pi(beta - tmp)


def _rlr(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    c = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
    if abs(c) > 1:
        return None
    p = _mod2pi(_TAU - math.acos(c))
    u = _mod2pi(alpha - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
    return u, p, _mod2pi(alpha - beta - u + p)


def _lrl(alpha: float, beta: float, d: float, t: _Trig) -> _Lengths | None:
    sa, sb, ca, cb, cab = t
    c = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0
    if abs(c) > 1:
        return None
    p = _mod2pi(_TAU - math.acos(c))
    u = _mod2pi(-alpha - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
    return u, p, _mod2pi(_mod2pi(beta) - alpha - u + p)


_SOLVE = dict(zip(WORDS, (_lsl, _rsr, _lsr, _rsl, _rlr, _lrl)))  # in WORDS' order: ties go to the first


def _normalised(
    start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float
) -> tuple[float, float, float, _Trig]:
    """alpha, beta and d of the normalised frame, and the trigonometry every word shares."""
    if not radius_m > 0.0:
        raise ValueError(f"radius_m must be > 0, got {radius_m!r}")
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    d = math.hypot(dx, dy) / radius_m
    theta = _mod2pi(math.atan2(dy, dx)) if d > 0 else 0.0
    alpha, beta = _mod2pi(start[2] - theta), _mod2pi(goal[2] - theta)
    trig = (math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta), math.cos(alpha - beta))
    return alpha, beta, d, trig


def dubins_word(
    start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float, word: str
) -> DubinsPath | None:
    """The path of one ``word`` from ``start`` to ``goal`` (x, y, heading_rad), or None if infeasible."""
    if word not in _SOLVE:
        raise ValueError(f"word must be one of {WORDS}, got {word!r}")
    lengths = _SOLVE[word](*_normalised(start, goal, radius_m))
    return None if lengths is None else DubinsPath(start, radius_m, word, lengths)


def _feasible(
    start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float
) -> Iterator[tuple[str, _Lengths]]:
    """Each feasible word and its lengths, in ``WORDS``' order (the frame's trigonometry taken once)."""
    frame = _normalised(start, goal, radius_m)
    for word, solve in _SOLVE.items():
        lengths = solve(*frame)
        if lengths is not None:
            yield word, lengths


def dubins_all(
    start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float
) -> list[DubinsPath]:
    """Every feasible word's path from ``start`` to ``goal``."""
    return [DubinsPath(start, radius_m, word, lengths) for word, lengths in _feasible(start, goal, radius_m)]


def dubins_shortest(start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float) -> DubinsPath:
    """The shortest Dubins path from ``start`` to ``goal`` (x, y metres; heading radians); of
    equally short ones the first in ``WORDS``. Only the winner becomes a path (callers ask often)."""
    best: tuple[float, str, _Lengths] | None = None
    for word, lengths in _feasible(start, goal, radius_m):
        length = radius_m * sum(lengths)  # as DubinsPath.length_m
        if best is None or length < best[0]:
            best = (length, word, lengths)
    if best is None:  # some word always fits (LSL or RSR at least); as min() over no paths
        raise ValueError("no Dubins path")
    return DubinsPath(start, radius_m, best[1], best[2])
