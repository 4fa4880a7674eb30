"""The waypoint legs the converter makes of a route's pieces, from arrays of the pieces (pure, numpy).

The pace of spray control's pump placement is taken again every round with the pieces cut at
new command points; a table of the pieces (``Pieces``) is built once and each round's cut table
from it, only the pieces a cut falls in taken one by one, instead of every piece every round.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .segments import Arc, split_segment

if TYPE_CHECKING:
    from .pace import PaceLimits
    from .route import RouteSegment

__all__ = [
    "Pieces",
    "straight_through_next",
    "route_legs",
    "legs_of",
    "cut_between",
    "split_pieces",
    "cut_table",
    "command_cuts",
    "states_at",
]


class Pieces:
    """A route's pieces as arrays, a row each: what the legs and the pace need of them (an
    arc's centre, radius and angles; a line's are NaN). One float array holds every number, so
    that taking or putting rows is a few array operations, not one per column."""

    __slots__ = ("line", "pump", "_f")

    def __init__(self, pieces: Sequence[RouteSegment]) -> None:
        rows = []
        for r in pieces:
            s = r.segment
            arc = (*s.center, s.radius_m, s.start_angle_rad, s.sweep_rad) if isinstance(s, Arc) else _NO_ARC
            rows.append((*s.start, *s.end, s.length_m, r.speed_m_s, *arc))
        self.line = np.array([not isinstance(r.segment, Arc) for r in pieces], dtype=bool)
        self.pump = np.array([r.pump for r in pieces], dtype=bool)
        self._f = np.array(rows, dtype=float).reshape(-1, 11)

    def __len__(self) -> int:
        return len(self._f)

    @property
    def start(self) -> np.ndarray:
        return self._f[:, 0:2]

    @property
    def end(self) -> np.ndarray:
        return self._f[:, 2:4]

    @property
    def length_m(self) -> np.ndarray:
        return self._f[:, 4]

    @property
    def speed_m_s(self) -> np.ndarray:
        return self._f[:, 5]

    @property
    def center(self) -> np.ndarray:
        return self._f[:, 6:8]

    @property
    def radius_m(self) -> np.ndarray:
        return self._f[:, 8]

    @property
    def angles_rad(self) -> np.ndarray:
        """Each arc's start angle and signed sweep."""
        return self._f[:, 9:11]

    def rows(self, take: np.ndarray) -> Pieces:
        """The pieces ``take`` (indices), in that order."""
        out = Pieces.__new__(Pieces)
        out.line, out.pump, out._f = self.line[take], self.pump[take], self._f[take]
        return out

    def put(self, at: np.ndarray, other: Pieces) -> None:
        """The rows ``at`` replaced by ``other``'s, in order."""
        self.line[at], self.pump[at], self._f[at] = other.line, other.pump, other._f


_NO_ARC = (math.nan,) * 5


def straight_through_next(pieces: Sequence[RouteSegment], pump: Sequence[bool] | None = None) -> np.ndarray:
    """For each piece, whether the next one goes on along its line at the same speed with the same
    pump command (the last: no), for all pieces at once: their joint needs no waypoint (one would
    make the vehicle brake towards it: every leg is rest to rest). ``pump``: the pieces' pump
    commands where they are not the pieces' own."""
    return _through(Pieces(pieces), None if pump is None else np.array(pump, dtype=bool))


def _through(t: Pieces, pump: np.ndarray | None) -> np.ndarray:
    """``straight_through_next`` of the table ``t`` (``pump``: its pump commands, if not its own)."""
    n = len(t)
    out = np.zeros(n, dtype=bool)
    if n < 2:
        return out
    line = t.line
    pump_on = t.pump if pump is None else pump
    speed = t.speed_m_s
    # only a line and the line after it can go straight through: an arc's ends are not asked for
    ends = np.where(line[:, None], np.hstack((t.start, t.end)), math.nan)
    x0, y0, x1, y1 = ends[:-1].T
    x2, y2 = ends[1:, 2], ends[1:, 3]
    ux, uy = x1 - x0, y1 - y0
    norm = np.hypot(ux, uy)
    a, b = speed[:-1], speed[1:]
    same_speed = np.abs(a - b) <= 1e-9 * np.maximum(np.abs(a), np.abs(b))  # math.isclose, rel_tol 1e-9
    on_line = np.abs((x2 - x0) * uy - (y2 - y0) * ux) < 1e-6 * norm
    out[:-1] = (
        line[:-1]
        & line[1:]
        & (pump_on[:-1] == pump_on[1:])
        & same_speed
        & (norm > 0)
        & on_line
        & ((x2 - x1) * ux + (y2 - y1) * uy > 0)
    )
    return out


def route_legs(
    segments: Sequence[RouteSegment], limits: PaceLimits, pump: Sequence[bool] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The waypoints the converter makes of ``segments`` (a line: its end unless the next piece goes
    straight through; an arc: the corners of the circumscribed polygon and its end, as
    ``mission.densify`` without the zone touch points), each leg's commanded speed, and the index
    of the segment each leg ends in. ``pump``: the pieces' pump commands where not their own."""
    return legs_of(Pieces(segments), limits, None if pump is None else np.array(pump, dtype=bool))


def legs_of(t: Pieces, limits: PaceLimits, pump: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``route_legs`` of the table ``t``."""
    tol, spacing = limits.chord_tol_m, limits.min_spacing_m
    real = np.flatnonzero(t.length_m > 1e-9)
    sub = t if len(real) == len(t) else t.rows(real)
    kept = real[~_through(sub, None if pump is None else pump[real])]
    if not len(kept):
        return (t.start[:1].copy() if len(t) else np.empty((0, 2))), np.empty(0), np.empty(0, int)
    arc_at = np.flatnonzero(~t.line[kept] & (t.length_m[kept] >= spacing))  # the kept arcs, in kept's order
    arcs = kept[arc_at]
    per = np.ones(len(kept), dtype=int)  # each kept piece's waypoints: an arc's n corners then its end
    corners = np.empty((0, 2))
    if len(arcs):
        radius = t.radius_m[arcs]
        signed = t.angles_rad[arcs, 1]
        sweep = np.abs(signed)
        by_tol = 2.0 * np.arccos(radius / (radius + tol))
        by_spacing = 2.0 * np.arctan(spacing / (2.0 * radius)) if spacing > 0 else np.zeros(len(arcs))
        n = np.maximum(1, np.ceil(sweep / np.maximum(by_tol, by_spacing) - 1e-9)).astype(int)
        step = sweep / n
        arc_of = np.repeat(np.arange(len(arcs)), n)
        k = np.arange(len(arc_of)) - np.repeat(np.cumsum(n) - n, n)
        start = t.angles_rad[arcs, 0]
        sign = np.where(signed >= 0.0, 1, -1)  # Arc.turn_sign
        ang = start[arc_of] + sign[arc_of] * step[arc_of] * (k + 0.5)
        rr = (radius / np.cos(step / 2.0))[arc_of]
        center = t.center[arcs][arc_of]
        corners = center + rr[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))
        per[arc_at] += n
    pts = np.empty((int(per.sum()), 2))
    last = np.cumsum(per) - 1
    pts[last] = t.end[kept]
    corner_rows = np.ones(len(pts), dtype=bool)
    corner_rows[last] = False
    pts[corner_rows] = corners
    speeds = np.repeat(t.speed_m_s[kept], per)
    return np.vstack((t.start[:1], pts)), speeds, np.repeat(kept, per)


def cut_between(lengths_m: np.ndarray, cuts: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each piece (``lengths_m`` long, in route order), the cuts (route distances, sorted)
    that fall inside it: the index of the first and one past the last; a cut within a nanometre
    of a piece's ends does not cut it. Also each piece's start (the lengths summed in order, as
    the route runs)."""
    ends = np.cumsum(np.asarray(lengths_m, dtype=float))
    starts = np.concatenate(([0.0], ends[:-1])) if len(ends) else ends
    at = np.asarray(cuts, dtype=float)
    return np.searchsorted(at, starts + 1e-9, side="right"), np.searchsorted(at, ends - 1e-9, side="left"), starts


def split_pieces(
    pieces: Sequence[RouteSegment], cuts: Sequence[float], first: np.ndarray, last: np.ndarray, starts: np.ndarray
) -> list[tuple[int, list[RouteSegment]]]:
    """The pieces with cuts inside (``cut_between``), each with its parts in order."""
    out = []
    for i in np.flatnonzero(last > first).tolist():
        r = pieces[i]
        seg, at = r.segment, float(starts[i])
        parts = []
        for k in range(int(first[i]), int(last[i])):
            a, b = split_segment(seg, cuts[k] - at)
            parts.append(r.on(a))
            seg, at = b, cuts[k]
        parts.append(r.on(seg))
        out.append((i, parts))
    return out


def cut_table(t: Pieces, pieces: Sequence[RouteSegment], cuts: Sequence[float]) -> Pieces:
    """The table of ``pieces`` (``t``) cut at ``cuts`` (sorted route distances), as ``Pieces`` of
    the cut pieces would be: the rows of the pieces no cut falls in taken from ``t``."""
    first, last, starts = cut_between(t.length_m, cuts)  # (the table's lengths: no pass over the pieces)
    split = split_pieces(pieces, cuts, first, last, starts)
    if not split:
        return t
    size = np.ones(len(t), dtype=int)
    for i, parts in split:
        size[i] = len(parts)
    out = t.rows(np.repeat(np.arange(len(t)), size))
    offset = np.cumsum(size) - size
    at = np.concatenate([offset[i] + np.arange(len(parts)) for i, parts in split])
    out.put(at, Pieces([p for _, parts in split for p in parts]))
    return out


def command_cuts(
    total_m: float, commands: Sequence[tuple[float, bool]], extra_cuts: Sequence[float] = ()
) -> list[float]:
    """Where pump ``commands`` ((route distance, on)) and ``extra_cuts`` cut a route ``total_m``
    long: sorted, each to the nanometre once, its ends left out."""
    cuts = sorted({round(d, 9) for d, _ in commands} | {round(d, 9) for d in extra_cuts})
    return [c for c in cuts if 0.0 < c < total_m]


def states_at(lengths_m: np.ndarray, commands: Sequence[tuple[float, bool]]) -> list[bool]:
    """The pump state in force over each of the cut pieces ``lengths_m`` long (in route order),
    given the ``commands`` ((route distance, on), in the order given: a placement moved past the
    next switch's comes out of order): off before the first."""
    mids = np.concatenate(([0.0], np.cumsum(lengths_m)[:-1])) + lengths_m / 2  # each piece's middle
    # the commands in force at each middle: those taken in order up to the first one beyond it
    reach = np.maximum.accumulate(np.array([d for d, _ in commands])) if commands else np.empty(0)
    taken = np.searchsorted(reach, mids, side="right")
    on: list[bool] = np.array([False] + [o for _, o in commands])[taken].tolist()
    return on
