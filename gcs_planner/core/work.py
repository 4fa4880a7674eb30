"""A spray-switched route's work (first pass start to last pass end) as prefix sums (its time as
flown, by ``core.pace``), and the places a sortie may end or start in it (pure: no I/O).

Work distances are metres along the route from the first pass's start. A sortie may end at a pass
end, or inside a pass on a straight stretch along the pass's own line that leaves a run-in of the
same stretch before it (so the next sortie can enter there on the line, at speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .pace import PaceLimits, route_pace
from .passes import Pass
from .route import Route, RouteSegment
from .segments import Arc, Line, Segment, arc_step_rad, points_along, split_segment

__all__ = ["Work", "Breaks", "breaks", "on_line", "legs_estimate", "distances_along", "sprayed_before"]

_EPS = 1e-6
_GRID_M = 1.0
_RESUME_TOL_M = 0.01  # breakpoints inside passes are looked for every metre


class Work:
    """The route between the first pass's start and the last pass's end, with prefix sums."""

    def __init__(self, route: Route, chord_tol_m: float, pace: PaceLimits | None = None) -> None:
        segs = route.segments
        kinds = [r.kind for r in segs]
        i0 = kinds.index("pass")
        i1 = len(kinds) - kinds[::-1].index("pass")
        kept = [k for k in range(i0, i1) if segs[k].segment.length_m > 1e-9]
        self.pieces = [segs[k] for k in kept]
        lengths = np.array([r.segment.length_m for r in self.pieces])
        speeds = np.array([r.speed_m_s for r in self.pieces])
        self.starts = np.concatenate(([0.0], np.cumsum(lengths)))
        self.total_m = float(self.starts[-1])
        spraying = np.array([r.spraying for r in self.pieces])
        self.spray = np.concatenate(([0.0], np.cumsum(lengths * spraying)))
        p = self.pieces
        loss = [0.0] + [route.limits.speed_change_loss_s(a.speed_m_s, b.speed_m_s) for a, b in zip(p, p[1:])]
        self.time = np.concatenate(([0.0], np.cumsum(lengths / speeds + np.array(loss))))
        if pace is not None:  # as flown: each piece ends when its last waypoint is reached
            flown, owner = route_pace(list(segs), pace)
            done = np.full(len(segs), np.nan)
            last = np.flatnonzero(np.append(owner[1:] != owner[:-1], True))
            done[owner[last]] = flown.reached_s[last]
            done = np.fmax.accumulate(np.nan_to_num(done, nan=0.0))
            t0 = done[i0 - 1] if i0 > 0 else 0.0
            self.time = np.concatenate(([0.0], done[kept] - t0))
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

    def piece_at(self, d: float) -> int:
        """Index of the piece at work distance ``d`` (a joint belongs to the piece it starts)."""
        return int(np.clip(np.searchsorted(self.starts, d, side="right") - 1, 0, len(self.pieces) - 1))

    def spray_resumes_at(self, sprayed_m: float) -> float | None:
        """The work distance where spraying goes on after the first ``sprayed_m`` metres of spray:
        inside the spraying piece it stopped in, or at the start of the next one (dry stretches
        in between need no redoing); None when nothing is left to spray."""
        # under a centimetre left of a piece is not redone: the items' positions (degE7) are that coarse
        after = np.flatnonzero(self.spraying & (self.spray[1:] > sprayed_m + _RESUME_TOL_M))
        if not len(after):
            return None
        k = int(after[0])
        return float(self.starts[k]) + max(0.0, sprayed_m - float(self.spray[k]))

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
            out.append(r.on(seg))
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


def _nearest(segments: list[Segment], p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each segment, the distance from ``p`` to it and the distance along it of its closest point."""
    n = len(segments)
    gap, along = np.empty(n), np.empty(n)
    lines = [k for k, sg in enumerate(segments) if isinstance(sg, Line)]
    arcs = [k for k, sg in enumerate(segments) if isinstance(sg, Arc)]
    if lines:
        a = np.array([segments[k].start for k in lines])
        b = np.array([segments[k].end for k in lines])
        ab = b - a
        den = np.maximum((ab * ab).sum(axis=1), 1e-18)
        t = np.clip(((p - a) * ab).sum(axis=1) / den, 0.0, 1.0)
        gap[lines] = np.hypot(*(a + t[:, None] * ab - p).T)
        along[lines] = t * np.sqrt(den)
    if arcs:
        arc_list = [sg for sg in segments if isinstance(sg, Arc)]
        c = np.array([g.center for g in arc_list])
        r = np.array([g.radius_m for g in arc_list])
        a0 = np.array([g.start_angle_rad for g in arc_list])
        sw = np.array([g.sweep_rad for g in arc_list])
        sign = np.where(sw >= 0.0, 1.0, -1.0)
        v = p - c
        rel = ((np.arctan2(v[:, 1], v[:, 0]) - a0) * sign) % (2.0 * math.pi)
        inside = rel <= np.abs(sw)
        ends = np.stack(
            [
                c + r[:, None] * np.column_stack((np.cos(a0), np.sin(a0))),
                c + r[:, None] * np.column_stack((np.cos(a0 + sw), np.sin(a0 + sw))),
            ]
        )
        d_ends = np.hypot(*(ends - p).transpose(2, 0, 1))
        to_end = d_ends[1] < d_ends[0]
        gap[arcs] = np.where(inside, np.abs(np.hypot(v[:, 0], v[:, 1]) - r), np.minimum(d_ends[0], d_ends[1]))
        along[arcs] = np.where(inside, rel * r, np.where(to_end, np.abs(sw) * r, 0.0))
    return gap, along


def distances_along(segments: list[Segment], points: np.ndarray, tol_m: float, from_m: float = 0.0) -> np.ndarray:
    """Path distances of ``points`` visited in order along ``segments`` (waypoints of the mission
    flying them): each is the first place at or after the previous one (the first: after
    ``from_m``) within ``tol_m`` of it.

    Raises ValueError naming the point that does not lie on the path.
    """
    starts = np.concatenate(([0.0], np.cumsum([sg.length_m for sg in segments])))
    out = np.empty(len(points))
    k = int(np.clip(np.searchsorted(starts, from_m, side="right") - 1, 0, max(0, len(segments) - 1)))
    at = from_m
    for i, p in enumerate(np.asarray(points, dtype=float)):
        gap, along = _nearest(segments[k:], p)
        d = starts[k : len(segments)] + along
        ok = np.flatnonzero((gap <= tol_m) & (d >= at - 1e-9))
        if not len(ok):
            raise ValueError(f"point {i} ({p[0]:.2f}, {p[1]:.2f}) is not on the path after {at:.1f} m")
        j = int(ok[0])
        if j + 1 < len(gap) and ok[1:2].tolist() == [j + 1] and gap[j + 1] < gap[j]:
            j += 1  # a corner just past a joint belongs to the piece it is closer to
        k, at = k + j, float(d[j])
        out[i] = at
    return out


def sprayed_before(route: Route, d_m: float) -> float:
    """Metres of spray on the ground when ``route`` has been flown ``d_m`` metres."""
    total, start = 0.0, 0.0
    for r in route.segments:
        length = r.segment.length_m
        if start >= d_m:
            break
        if r.spraying:
            total += min(length, d_m - start)
        start += length
    return total
