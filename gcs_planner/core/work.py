"""A spray-switched route's work (first pass start to last pass end) as prefix sums, and the
places a sortie may end or start in it (pure: no I/O).

Work distances are metres along the route from the first pass's start. A sortie may end at a pass
end, or inside a pass on a straight stretch along the pass's own line that leaves a run-in of the
same stretch before it (so the next sortie can enter there on the line, at speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .passes import Pass
from .route import Route, RouteSegment
from .segments import Line, Segment, arc_step_rad, points_along, split_segment

__all__ = ["Work", "Breaks", "breaks", "on_line", "legs_estimate"]

_EPS = 1e-6
_GRID_M = 1.0  # breakpoints inside passes are looked for every metre


class Work:
    """The route between the first pass's start and the last pass's end, with prefix sums."""

    def __init__(self, route: Route, chord_tol_m: float) -> None:
        segs = route.segments
        kinds = [r.kind for r in segs]
        i0 = kinds.index("pass")
        i1 = len(kinds) - kinds[::-1].index("pass")
        self.pieces = [r for r in segs[i0:i1] if r.segment.length_m > 1e-9]
        lengths = np.array([r.segment.length_m for r in self.pieces])
        speeds = np.array([r.speed_m_s for r in self.pieces])
        self.starts = np.concatenate(([0.0], np.cumsum(lengths)))
        self.total_m = float(self.starts[-1])
        spraying = np.array([r.spraying for r in self.pieces])
        self.spray = np.concatenate(([0.0], np.cumsum(lengths * spraying)))
        p = self.pieces
        loss = [0.0] + [route.limits.speed_change_loss_s(a.speed_m_s, b.speed_m_s) for a, b in zip(p, p[1:])]
        self.time = np.concatenate(([0.0], np.cumsum(lengths / speeds + np.array(loss))))
        legs = np.array([legs_estimate(r.segment, chord_tol_m) for r in self.pieces], dtype=float)
        changes = np.array(
            [0.0]
            + [
                float(not math.isclose(a.speed_m_s, b.speed_m_s)) + float(a.pump != b.pump)
                for a, b in zip(self.pieces, self.pieces[1:])
            ]
        )
        self.items = np.concatenate(([0.0], np.cumsum(legs + changes)))
        self.spraying = spraying
        self.lengths = lengths
        self.speed_m_s = route.limits.speed_m_s

    def _at(self, prefix: np.ndarray, d: np.ndarray, linear: np.ndarray | None = None) -> np.ndarray:
        """A prefix sum at route distances ``d`` (linear within a piece, or stepped where ``linear`` is 0)."""
        k = np.clip(np.searchsorted(self.starts, d, side="right") - 1, 0, len(self.pieces) - 1)
        frac = np.clip((d - self.starts[k]) / np.maximum(self.lengths[k], 1e-12), 0.0, 1.0)
        step = prefix[k + 1] - prefix[k]
        out: np.ndarray = prefix[k] + (frac if linear is None else frac * linear[k]) * step
        return out

    def sprayed(self, d: np.ndarray) -> np.ndarray:
        return self._at(self.spray, d)

    def seconds(self, d: np.ndarray) -> np.ndarray:
        return self._at(self.time, d)

    def legs(self, d: np.ndarray) -> np.ndarray:
        return self._at(self.items, d, np.ones(len(self.pieces)))

    def points(self, d: np.ndarray) -> np.ndarray:
        return points_along([r.segment for r in self.pieces], d)

    def cut(self, a: float, b: float) -> list[RouteSegment]:
        """The pieces between route distances ``a`` and ``b``, split at both."""
        out: list[RouteSegment] = []
        for k, r in enumerate(self.pieces):
            s0, s1 = float(self.starts[k]), float(self.starts[k + 1])
            if s1 <= a + _EPS or s0 >= b - _EPS:
                continue
            seg = r.segment
            if b < s1 - _EPS:
                seg = split_segment(seg, b - s0)[0]
            if a > s0 + _EPS:
                seg = split_segment(seg, a - s0)[1]
            out.append(replace(r, segment=seg))
        return out


def legs_estimate(seg: Segment, chord_tol_m: float) -> int:
    """Waypoints the converter makes of ``seg``: one for a line, about one per chord step for an arc."""
    if isinstance(seg, Line):
        return 1
    return math.ceil(abs(seg.sweep_rad) / arc_step_rad(seg.radius_m, chord_tol_m)) + 1


@dataclass(frozen=True, slots=True)
class Breaks:
    """Where a sortie may end: route distance, where the next one starts, and whether it is a pass end."""

    at: np.ndarray
    next_at: np.ndarray
    pass_end: np.ndarray
    xy: np.ndarray
    next_xy: np.ndarray
    pass_of: np.ndarray  # index into Work.pieces of the pass piece the break is on (for its heading)
    next_pass_of: np.ndarray


def breaks(work: Work, run_in_m: float, passes: dict[int, Pass]) -> Breaks:
    """Every pass end, and points every metre along straight on-line stretches of passes that
    leave ``run_in_m`` of the same straight stretch before them."""
    at, nxt, end, on, next_on = [], [], [], [], []
    pieces = work.pieces
    pass_starts = [k for k, r in enumerate(pieces) if r.kind == "pass" and (k == 0 or pieces[k - 1].kind != "pass")]
    for k, r in enumerate(pieces):
        if r.kind == "pass" and (k + 1 == len(pieces) or pieces[k + 1].kind != "pass"):
            later = [j for j in pass_starts if j > k]
            at.append(float(work.starts[k + 1]))
            nxt.append(float(work.starts[later[0]]) if later else work.total_m)
            end.append(True)
            on.append(k)
            next_on.append(later[0] if later else k)
    # straight runs on the pass line: consecutive collinear Line pieces of one pass
    k = 0
    while k < len(pieces):
        if not on_line(pieces[k], passes):
            k += 1
            continue
        j = k
        same = pieces[k].pass_index
        while j + 1 < len(pieces) and on_line(pieces[j + 1], passes) and pieces[j + 1].pass_index == same:
            j += 1
        lo, hi = float(work.starts[k]) + run_in_m, float(work.starts[j + 1]) - 0.5
        grid = np.arange(math.ceil(lo / _GRID_M) * _GRID_M, hi, _GRID_M) if hi > lo else np.empty(0)
        for d in grid:
            p = int(np.searchsorted(work.starts, d, side="right") - 1)
            at.append(float(d))
            nxt.append(float(d))
            end.append(False)
            on.append(p)
            next_on.append(p)
        k = j + 1
    order = np.argsort(np.array(at), kind="stable")
    at_a, nxt_a = np.array(at)[order], np.array(nxt)[order]
    return Breaks(
        at_a,
        nxt_a,
        np.array(end)[order],
        work.points(at_a),
        work.points(nxt_a),
        np.array(on)[order],
        np.array(next_on)[order],
    )


def on_line(r: RouteSegment, passes: dict[int, Pass]) -> bool:
    """A straight piece of a pass flown along the pass's own line (not a detour's tangent)."""
    if r.kind != "pass" or not isinstance(r.segment, Line) or r.pass_index is None:
        return False
    p = passes[r.pass_index]
    ux, uy = p.direction
    (x0, y0), (x1, y1) = r.segment.start, r.segment.end
    across = abs((x0 - p.start[0]) * uy - (y0 - p.start[1]) * ux) + abs((x1 - p.start[0]) * uy - (y1 - p.start[1]) * ux)
    return across < 1e-6 and (x1 - x0) * ux + (y1 - y0) * uy > 0
