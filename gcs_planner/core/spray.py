"""Spray control: where the pump is on, and where its commands go given its latency.

``pass``: on from each pass's start to its end (the paper's behaviour). ``section``: along each
pass the boom (2 r_p, square to the track) is checked every ``step_m``; the pump is off where the
boom would put nothing new on the target (all of it outside the field, over zones, or on target
already sprayed by earlier passes). Beyond that, stretches where the boom puts less than half
its width on new target are switched off too, best ratio of waste avoided (overlap and outside)
to skip created first, while the extra skip stays within ``skip_budget`` of pass mode's skip.
Off-gaps shorter than ``min_spray_segment_m`` are bridged. Either way the pump is off over turns
and transits, and every switch is commanded ``pump_latency_s`` early (what the vehicle flies in
that time at its pace there, ``core.pace.pump_commands``), so the spray itself starts and stops
at the planned points.

The steps are weighed exactly but only where the boom meets an edge: each straight piece's swath
less the target still to spray, projected onto the piece, gives the stretches where anything but
new target lies under the boom (arcs and joints are taken whole); every other step is wholly on
new target (on, nothing wasted) and needs no polygon at all. A weighed step's areas come in
closed form from the geometry's edges (``step_areas``: slabs of the lines' swaths, annular
sectors of the arcs'), for all the steps of a pass at once.
"""

from __future__ import annotations

import bisect
import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .bands import swath_unions
from .coverage import (
    LocalClip,
    PassUnions,
    SharedFootprints,
    areas_within,
    boxes_meet,
    footprints,
    own_copy,
    pass_frame,
    skip_and_unions,
    turned_bounds,
    turned_meet,
)
from .legs import command_cuts, cut_between, split_pieces, states_at
from .modes import SprayMode
from .pace import PaceLimits, pump_commands
from .route import Route, RouteSegment
from .segments import Arc, Line, Segment, points_along, swath_bounds
from .step_areas import Part, piece_parts, swath_step_areas

__all__ = ["SprayControl", "apply_spray_control", "stamp_pump"]

_THIN_M = 1e-3  # neighbouring swaths share their edges exactly: containment is tested a millimetre narrower
# a pass's reach, where an earlier swath must be to have sprayed under the boom: its pieces'
# swaths and the swaths of its steps on arcs tighter than r_p (their chords' buffers, which may
# stick out of the pieces' by a few centimetres), grown by this margin for rounding
_REACH_M = 0.01
_EPS_M = 1e-6
_SLIVER_M2 = 1e-9
_CIRCLE_RAD = np.linspace(0.0, 2.0 * math.pi, 17)[:-1]  # a whole circle's hull corners


@dataclass(frozen=True, slots=True)
class SprayControl:
    mode: str = "pass"  # pass | section
    pump_latency_s: float = 0.3
    min_spray_segment_m: float = 1.0
    step_m: float = 0.25
    useful_fraction: float = 0.001  # less new target than this share of the boom: nothing to spray
    skip_budget: float = 0.01  # section mode may leave this share more skip than pass mode, no more
    partial_fraction: float = 0.5  # stretches with less new target than this share are candidates
    pace: PaceLimits | None = None  # how the vehicle flies (default: ArduCopter's, at the route's limits)

    def __post_init__(self) -> None:
        if self.mode not in tuple(SprayMode):
            raise ValueError(f"mode must be pass or section, got {self.mode!r}")
        if self.pump_latency_s < 0 or self.min_spray_segment_m < 0:
            raise ValueError("pump_latency_s and min_spray_segment_m must be >= 0")


def _split_at(pieces: Sequence[RouteSegment], cuts: Sequence[float]) -> list[RouteSegment]:
    """``pieces`` cut at the route distances ``cuts`` (sorted); a piece with no cut inside stays
    itself (``legs.cut_between``: the pieces a cut falls in are found for all at once)."""
    if len(cuts) == 0 or not pieces:
        return list(pieces)
    out: list[RouteSegment] = []
    done = 0
    lengths = np.array([r.segment.length_m for r in pieces])
    for i, parts in split_pieces(pieces, cuts, *cut_between(lengths, cuts)):
        out.extend(pieces[done:i])
        out.extend(parts)
        done = i + 1
    out.extend(pieces[done:])
    return out


def _true_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def _runs_at(n: int, idx: np.ndarray, at_idx: np.ndarray, elsewhere: bool) -> tuple[np.ndarray, np.ndarray]:
    """``_true_runs`` of the mask of ``n`` that is ``at_idx`` at the sorted steps ``idx`` and
    ``elsewhere`` at every other step, from those steps alone."""
    if elsewhere:  # the runs between the steps that are off
        off = idx[~at_idx]
        start, end = np.concatenate(([0], off + 1)), np.concatenate((off, [n]))
        keep = start < end
        return start[keep], end[keep]
    on = idx[at_idx]
    if not len(on):
        return on, on
    cut = np.flatnonzero(np.diff(on) != 1)
    return on[np.concatenate(([0], cut + 1))], on[np.concatenate((cut, [len(on) - 1]))] + 1


def _on_runs(
    starts: np.ndarray, ends: np.ndarray, step: float, total: float, min_gap: float
) -> list[tuple[float, float]]:
    """The steps' runs with the pump on -> (from, to) distances; short gaps bridged."""
    runs: list[list[float]] = []
    for i, j in zip(starts.tolist(), ends.tolist()):
        lo, hi = float(i * step), min(total, float(j * step))
        if runs and lo - runs[-1][1] < max(min_gap, 1e-9):
            runs[-1][1] = hi  # bridge a short gap
        else:
            runs.append([lo, hi])
    if runs:
        runs[0][0] = 0.0 if runs[0][0] < min_gap else runs[0][0]
        runs[-1][1] = total if total - runs[-1][1] < min_gap else runs[-1][1]
    return [(a, b) for a, b in runs]


def apply_spray_control(
    route: Route,
    field: BaseGeometry,
    target: BaseGeometry,
    spray_radius_m: float,
    control: SprayControl,
    pass_skip_m2: float | None = None,
    shared: SharedFootprints | None = None,
) -> Route:
    """``route`` with its pieces cut where the spray switches, ``spraying`` and ``pump_on`` set.

    ``pass_skip_m2``: the skip of pass control on this route when the caller has it already
    (section control's skip budget is a share of it); computed only if a stretch needs it.
    ``shared``: arc footprints shared with the coverage that follows (built here if not given).
    """
    passed_in = shared is not None
    shared = SharedFootprints() if shared is None else shared
    pieces = [r if r.kind == "pass" or not r.spraying else r.sprayed(False, r.pump_on) for r in route.segments]
    # the passes as blocks of consecutive pieces
    blocks: list[tuple[int, int]] = []
    for i, r in enumerate(pieces):
        if r.kind == "pass" and (i == 0 or pieces[i - 1].kind != "pass" or pieces[i - 1].pass_index != r.pass_index):
            blocks.append((i, i))
        if r.kind == "pass":
            blocks[-1] = (blocks[-1][0], i + 1)
    starts = np.concatenate([[0.0], np.cumsum([r.segment.length_m for r in pieces])])
    physical: list[tuple[float, float]] = []  # route distances where spray is on
    section = None
    if control.mode == "section":

        def pass_skip() -> tuple[float, PassUnions]:
            if pass_skip_m2 is not None:
                return pass_skip_m2, {}
            spraying = [(r.pass_index or 0, r.segment) for r in pieces if r.kind == "pass"]
            return skip_and_unions(target, spraying, spray_radius_m, shared)

        passes = [r.segment for r in pieces if r.kind == "pass"]
        section = _Section(field, target, spray_radius_m, control, pass_skip, passes, shared)
        section.expect([[r.segment for r in pieces[b0:b1]] for b0, b1 in blocks])
    for b0, b1 in blocks:
        total = float(starts[b1] - starts[b0])
        runs = [(0.0, total)] if section is None else section.runs(pieces[b0:b1], total)
        for a, b in runs:
            physical.append((float(starts[b0]) + a, float(starts[b0]) + b))
    pace = control.pace or PaceLimits(route.limits.max_lateral_accel_m_s2)
    commands = pump_commands(pieces, physical, control.pump_latency_s, pace)  # early by the pace flown there
    stamped = stamp_pump(pieces, commands, [d for a, b in physical for d in (a, b)])
    on_from = [a for a, _ in physical]
    out = []
    pos = 0.0
    for r in stamped:
        mid = pos + r.segment.length_m / 2
        on = r.kind == "pass" and _within(physical, on_from, mid)
        out.append(r if r.spraying == on else r.sprayed(on, r.pump_on))  # (an unchanged piece is itself)
        pos += r.segment.length_m
    if passed_in:
        shared.keep_only([r.segment for r in out if r.spraying])  # what the caller's coverage asks for next
    return replace(route, segments=tuple(out))


def stamp_pump(
    pieces: Sequence[RouteSegment], commands: Sequence[tuple[float, bool]], extra_cuts: Sequence[float] = ()
) -> list[RouteSegment]:
    """``pieces`` cut where the pump commands ((route distance, on), sorted) and ``extra_cuts``
    fall, each piece carrying the pump state in force over it (``pump_on``)."""
    cut, on = pump_states(pieces, commands, extra_cuts)
    return [r if r.pump_on is state else r.sprayed(r.spraying, state) for r, state in zip(cut, on)]


def pump_states(
    pieces: Sequence[RouteSegment], commands: Sequence[tuple[float, bool]], extra_cuts: Sequence[float] = ()
) -> tuple[list[RouteSegment], list[bool]]:
    """``stamp_pump``'s pieces, their pump states beside them instead of in them."""
    total = sum(r.segment.length_m for r in pieces)
    cut = _split_at(pieces, command_cuts(total, commands, extra_cuts))
    return cut, states_at(np.array([r.segment.length_m for r in cut]), commands)


def _within(runs: list[tuple[float, float]], run_starts: list[float], d: float) -> bool:
    """``d`` lies in one of the sorted, disjoint ``runs``."""
    k = bisect.bisect_right(run_starts, d) - 1
    return any(runs[i][0] <= d <= runs[i][1] for i in (k - 1, k) if 0 <= i < len(runs))


def _pieces_between(block: list[RouteSegment], runs: list[tuple[float, float]]) -> list[Segment]:
    """The parts of a pass's segments inside the on-runs (block-local distances)."""
    cuts = sorted({d for run in runs for d in run})
    cut = _split_at(block, [c for c in cuts if c > 0])
    out, pos = [], 0.0
    for r in cut:
        mid = pos + r.segment.length_m / 2
        if any(a <= mid <= b for a, b in runs):
            out.append(r.segment)
        pos += r.segment.length_m
    return out


def _edge_steps(
    segs: list[Segment], n: int, step: float, remaining: BaseGeometry, r_p: float, thin: np.ndarray | None = None
) -> np.ndarray:
    """Indices of the steps whose (thin) swath may reach beyond ``remaining``: all others lie
    wholly on it. Found exactly: each line's thin swath (``thin``, one per piece, if built) less
    ``remaining``, each part projected onto the line; arcs and the joints between pieces are
    taken whole."""
    lengths = np.array([s.length_m for s in segs])
    offsets = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))
    lo: list[np.ndarray] = []
    hi: list[np.ndarray] = []
    for k, seg in enumerate(segs):
        if isinstance(seg, Arc) or k > 0:
            end = offsets[k] + (lengths[k] if isinstance(seg, Arc) else 0.0)
            lo.append(np.array([offsets[k]]))
            hi.append(np.array([end]))
    lines = [k for k, seg in enumerate(segs) if not isinstance(seg, Arc) and lengths[k] > 0.0]
    if lines:
        swaths = footprints([segs[k] for k in lines], r_p - _THIN_M) if thin is None else thin[lines]
        beyond = shapely.difference(swaths, remaining)
        parts, owner = shapely.get_parts(beyond, return_index=True)
        # slivers where a swath edge runs along the field's: nothing the steps' areas would notice
        real = shapely.area(parts) > _SLIVER_M2
        parts, owner = parts[real], owner[real]
        if len(parts):
            xy, part = shapely.get_coordinates(parts, return_index=True)
            which = np.asarray(lines)[owner[part]]
            x0 = np.array([segs[k].start for k in lines])[owner[part]]
            x1 = np.array([segs[k].end for k in lines])[owner[part]]
            u = (x1 - x0) / lengths[which][:, None]
            s = np.clip(((xy - x0) * u).sum(axis=1), 0.0, lengths[which]) + offsets[which]
            a = np.full(len(parts), np.inf)
            b = np.full(len(parts), -np.inf)
            np.minimum.at(a, part, s)
            np.maximum.at(b, part, s)
            lo.append(a[a <= b])  # empty parts have no coordinates
            hi.append(b[a <= b])
    mark = np.zeros(n + 1, dtype=int)
    if lo:
        a, b = np.concatenate(lo), np.concatenate(hi)
        i0 = np.clip(np.floor((a - _EPS_M) / step), 0, n - 1).astype(int)
        i1 = np.clip(np.floor((b + _EPS_M) / step), 0, n - 1).astype(int)
        np.add.at(mark, i0, 1)
        np.add.at(mark, i1 + 1, -1)
    return np.flatnonzero(np.cumsum(mark)[:n] > 0)


def _tight_steps(segs: Sequence[Segment], parts: list[Part], count: int, r_p: float) -> np.ndarray:
    """Which of ``count`` steps (``parts``: ``piece_parts`` of them) touch an arc tighter than
    ``r_p``: their swath folds over the arc's centre, and they are weighed as their chords'
    buffers (``_chord_swaths``)."""
    tight = np.zeros(count, dtype=bool)
    for k, j, _, _ in parts:
        seg = segs[k]
        if isinstance(seg, Arc) and seg.radius_m < r_p:
            tight[j] = True
    return tight


def _chord_swaths(
    segs: Sequence[Segment], at: np.ndarray, idx: np.ndarray, half_widths_m: Sequence[float]
) -> list[np.ndarray]:
    """What a boom of each of ``half_widths_m`` sweeps along the steps ``idx`` taken as the
    polylines through their five points ``at[4 * idx + 0..4]`` (flat ends), as a boom sweeps a
    path that folds over a tight arc's centre."""
    pts = points_along(segs, at[4 * idx[:, None] + np.arange(5)].ravel()).reshape(-1, 5, 2)
    lines = shapely.linestrings(pts)
    return [np.asarray(shapely.buffer(lines, w, cap_style="flat", quad_segs=8)) for w in half_widths_m]


def _step_grid(total: float, step_m: float) -> tuple[int, float, np.ndarray]:
    """A pass's steps: their count, their length and the distances of their quarter points."""
    n = max(1, math.ceil(total / step_m))
    return n, total / n, np.linspace(0.0, total, 4 * n + 1)


def _arc_hulls(arcs: Sequence[Arc], half_width_m: float, fold_m: float) -> np.ndarray:
    """A polygon of a few vertices holding each arc's swath (``half_width_m`` each side): the
    sector from the centre to the outer arc's circumscribed polygon, grown by what the swath
    folds beyond the centre where the arc is tighter than the half width; or, for an arc tighter
    than ``fold_m`` or sweeping over half a turn, the circumscribed polygon of the whole outer
    circle (it holds all within that radius of the centre: a boom of half width ``fold_m`` swept
    along the arc's chords too). For the test of which earlier swaths a pass meets, where a few
    more is harmless. Built for all arcs at once."""
    if not len(arcs):
        return np.empty(0, dtype=object)
    radius = np.array([a.radius_m for a in arcs])
    sweep = np.array([a.sweep_rad for a in arcs])
    start = np.array([a.start_angle_rad for a in arcs])
    centre = np.array([a.center for a in arcs], dtype=float)
    outer = radius + half_width_m
    whole = (radius < fold_m) | (np.abs(sweep) > math.pi)
    n = np.maximum(1, np.ceil(np.abs(sweep) / 0.5)).astype(int)
    step = sweep / n
    # each ring: a whole circle's 16 corners; a sector's centre, its start, n corners and its end
    size = np.where(whole, 16, n + 3)
    arc_of = np.repeat(np.arange(len(arcs)), size)
    k = np.arange(len(arc_of)) - np.repeat(np.cumsum(size) - size, size)
    ang = np.empty(len(arc_of))
    rr = np.empty(len(arc_of))
    w = whole[arc_of]
    ang[w] = _CIRCLE_RAD[k[w]]
    rr[w] = (outer / math.cos(math.pi / 16.0))[arc_of[w]]
    a_k, a_n, a_i = k[~w], n[arc_of[~w]], arc_of[~w]
    corner = (a_k >= 2) & (a_k <= a_n + 1)
    ang[~w] = np.where(
        corner, start[a_i] + step[a_i] * (a_k - 2 + 0.5), np.where(a_k == 1, start[a_i], start[a_i] + sweep[a_i])
    )
    rr[~w] = np.where(corner, outer[a_i] / np.cos(step[a_i] / 2.0), outer[a_i])
    xy = centre[arc_of] + rr[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))
    tip = ~w & (k == 0)
    xy[tip] = centre[arc_of[tip]]
    hulls = shapely.polygons(shapely.linearrings(xy, indices=arc_of))
    # a millimetre round: the swath's radial ends lie on the sector's sides, which rounding must
    # not cut; a sector grown by what its swath folds beyond the centre as well
    grow = _THIN_M + np.where(whole, 0.0, np.maximum(0.0, half_width_m - radius))
    return np.asarray(shapely.buffer(hulls, grow, join_style="mitre", mitre_limit=10.0))


class _Section:
    """Section control pass by pass in flight order: what each pass has left to spray."""

    def __init__(
        self,
        field: BaseGeometry,
        target: BaseGeometry,
        r_p: float,
        control: SprayControl,
        pass_skip: Callable[[], tuple[float, PassUnions]],
        segments: Sequence[Segment] = (),
        shared: SharedFootprints | None = None,
    ) -> None:
        self.field, self.target = LocalClip.pair(field, target)
        self._shared = shared
        self.r_p, self.control = r_p, control
        # every straight pass piece's padded and thin swath, built in bulk up front (the same
        # polygons; the arcs' sectors, thousands of vertices each, are built pass by pass)
        lines = [seg for seg in segments if isinstance(seg, Line)]
        self._at = {id(seg): i for i, seg in enumerate(lines)}
        self._padded = footprints(lines, r_p + _REACH_M)
        arcs = [seg for seg in segments if isinstance(seg, Arc)]
        self._hull_at = {id(seg): i for i, seg in enumerate(arcs)}
        self._hulls = _arc_hulls(arcs, r_p + _REACH_M, r_p)  # (the same margin)
        self._thin = footprints(lines, r_p - _THIN_M)
        self._full = footprints(lines, r_p)  # what a piece sprayed whole puts down
        self._pass_skip = pass_skip
        self._budget: float | None = None  # skip we may add, m^2
        self._unions: PassUnions = {}  # the passes' swath unions that pass control's skip found
        self.done: list[BaseGeometry] = []  # the swaths sprayed so far, pass by pass
        self._frame = pass_frame(segments)  # the passes' direction, where they are tilted
        # their boxes, a row per pass: plain (columns 0-3) and in the passes' frame (4-7)
        self._done_boxes = np.empty((max(len(segments), 1), 8))

    @property
    def budget(self) -> float:
        if self._budget is None:
            skip, self._unions = self._pass_skip()
            self._budget = self.control.skip_budget * skip
        return self._budget

    def _swaths(self, segs: list[Segment], built: np.ndarray, radius_m: float, arcs: bool = True) -> np.ndarray:
        """The swaths of ``segs`` (pieces of the route) from ``built``; the others built now (the
        arcs' only with ``arcs``, else None)."""
        at = np.array([self._at.get(id(seg), -1) for seg in segs], dtype=int)
        out = np.empty(len(segs), dtype=object)
        have = at >= 0
        out[have] = built[at[have]]
        new = [int(i) for i in np.flatnonzero(~have) if arcs or isinstance(segs[i], Line)]
        if new:
            out[new] = footprints([segs[i] for i in new], radius_m, self._shared)
        return out

    def _near(self, segs: Sequence[Segment], tight: np.ndarray | None = None) -> tuple[float, float, float, float]:
        """The box of a pass's neighbourhood, where its work is done: the box of its reach
        (``_reach``; ``tight``: its ``_tight_reach`` if built), so that every step's swath lies
        inside (intersections with the whole field's geometry are slow)."""
        x0, y0, x1, y1 = swath_bounds(segs, self.r_p, _REACH_M)
        tight = self._tight_reach(segs) if tight is None else tight
        if len(tight):
            b = shapely.total_bounds(tight)
            x0, y0, x1, y1 = min(x0, b[0]), min(y0, b[1]), max(x1, b[2]), max(y1, b[3])
        return (x0, y0, x1, y1)

    def _tight_reach(self, segs: Sequence[Segment]) -> np.ndarray:
        """The swaths of a pass's steps on arcs tighter than r_p, grown by the reach's margin (none
        where it has no such arc). On the steps of the pieces' lengths summed here, the same for
        ``expect`` and ``_useful_runs``: the pass's box is the key of its cut of the target."""
        if not any(isinstance(seg, Arc) and seg.radius_m < self.r_p for seg in segs):
            return np.empty(0, dtype=object)
        n, _, at = _step_grid(sum(seg.length_m for seg in segs), self.control.step_m)
        every = np.arange(n)
        tight = every[_tight_steps(segs, piece_parts(segs, at[0:-1:4], at[4::4]), n, self.r_p)]
        return _chord_swaths(segs, at, tight, [self.r_p + _REACH_M])[0]

    def _reach(self, segs: Sequence[Segment], tight: np.ndarray) -> np.ndarray:
        """Polygons holding every step's swath of a pass: only the earlier swaths that meet one
        can have sprayed under its boom. Its lines' swaths and its arcs' (held in polygons of a
        few vertices: a few more may meet), each grown by the margin, and its tight steps'
        (``tight``: its ``_tight_reach``); one of them meets a swath exactly when their union
        does."""
        reach = self._swaths(list(segs), self._padded, self.r_p + _REACH_M, arcs=False)
        arcs = [i for i, seg in enumerate(segs) if isinstance(seg, Arc)]
        if arcs:
            reach[arcs] = self._hulls[[self._hull_at[id(segs[i])] for i in arcs]]
        return np.concatenate((reach, tight)) if len(tight) else reach

    def expect(self, blocks: Sequence[Sequence[Segment]]) -> None:
        """The passes to come, in order: the target and field cut to their boxes in bulk."""
        near = [self._near(segs) for segs in blocks]
        self.target.expect(near)
        if self.field is not self.target:
            self.field.expect(near)

    def runs(self, block: list[RouteSegment], total: float) -> list[tuple[float, float]]:
        """On-runs (block distances) of one pass; its sprayed swath is remembered for the next."""
        runs = self._useful_runs(block, total)
        on_pieces = _pieces_between(block, runs)
        known = self._unions.pop(block[0].pass_index or 0, None)
        if on_pieces:
            if known is not None and len(known[0]) == len(on_pieces) and all(map(operator.is_, known[0], on_pieces)):
                done = known[1]  # sprayed whole: the union pass control's skip built
            else:
                swaths = self._swaths(on_pieces, self._full, self.r_p)
                done = swath_unions([on_pieces], [swaths], self.r_p)[0][0]
                if any(done is swath for swath in swaths):  # a footprint shared with other stages
                    done = own_copy(done)
            shapely.prepare(done)  # later passes test their reach against it: an index, built once
            if len(self.done) == len(self._done_boxes):
                self._done_boxes = np.vstack((self._done_boxes, np.empty_like(self._done_boxes)))
            self._done_boxes[len(self.done), :4] = done.bounds
            if self._frame is not None:
                self._done_boxes[len(self.done), 4:] = turned_bounds(np.array([done]), self._frame)[0]
            self.done.append(done)
        return runs

    def _useful_runs(self, block: list[RouteSegment], total: float) -> list[tuple[float, float]]:
        """Each ``step_m`` piece's swath weighed exactly, where it meets an edge."""
        control, r_p = self.control, self.r_p
        segs = [r.segment for r in block]
        n, step, at = _step_grid(total, control.step_m)
        tight = self._tight_reach(segs)  # (built once for the box and the reach)
        box = self._near(segs, tight)
        target, field = self.target.box(*box), self.field.box(*box)
        reach = self._reach(segs, tight)
        b = self._done_boxes[: len(self.done)]
        close = boxes_meet(b[:, :4], np.array([box]))
        if self._frame is not None and close.any():  # tilted passes: their boxes in the passes' frame
            t = turned_bounds(reach, self._frame)
            close &= turned_meet(b[:, 4:], np.hstack((t[:, :2].min(axis=0), t[:, 2:].max(axis=0)))[None])
        near = [self.done[i] for i in np.flatnonzero(close)]
        earlier = []
        if near:  # the exact test for all of them in one call
            meets = shapely.intersects(np.array(near, dtype=object)[:, None], reach[None, :]).any(axis=1)
            earlier = [g for g, hit in zip(near, meets.tolist()) if hit]
        remaining = target
        for swath in earlier:  # one at a time: cheaper than their union first (a pass's neighbours overlap)
            remaining = remaining.difference(swath)
        cell = 2 * r_p * step
        useful = np.full(n, cell)
        waste = np.zeros(n)
        flags = np.ones(n, dtype=bool)
        idx = _edge_steps(segs, n, step, remaining, r_p, self._swaths(segs, self._thin, r_p - _THIN_M, arcs=False))
        if len(idx):
            new, on_target, in_field, full = self._weigh(segs, at, idx, (remaining, target, field))
            useful[idx] = new
            # what spraying here wastes: a second layer on target, and spray outside the field
            waste[idx] = (on_target - new) + (full - in_field)
            flags[idx] = new > control.useful_fraction * cell
        # stretches worth switching off although they would leave a little skip (the steps off
        # the edges are wholly on new target: weak only if a share of 1 or more counts as weak)
        weak_elsewhere = bool(cell < control.partial_fraction * cell)
        weak_at = flags[idx] & (useful[idx] < control.partial_fraction * cell)
        candidates = []
        for i, j in zip(*_runs_at(n, idx, weak_at, weak_elsewhere)):
            cost, gain = float(useful[i:j].sum()), float(waste[i:j].sum())
            if gain > _SLIVER_M2:  # rounding noise saves nothing: no skip for it
                candidates.append((gain / max(cost, 1e-12), cost, int(i), int(j)))
        for _, cost, i, j in sorted(candidates, reverse=True):
            if cost <= self.budget:
                flags[i:j] = False
                self._budget = self.budget - cost
        # every step switched off is one of ``idx`` unless weak steps lie elsewhere too
        on = _true_runs(flags) if weak_elsewhere else _runs_at(n, idx, flags[idx], True)
        return _on_runs(*on, step, total, control.min_spray_segment_m)

    def _weigh(
        self, segs: list[Segment], at: np.ndarray, idx: np.ndarray, geoms: tuple[BaseGeometry, ...]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Areas of ``geoms`` (remaining, target, field) under the steps ``idx``, and the steps' own.

        In closed form (``swath_step_areas``): each step's swath is the slabs of the lines' and
        the annular sectors of the arcs' swaths it spans. Steps on an arc tighter than r_p (its
        swath folds over the centre) are their path's polyline buffered, as a boom sweeps it,
        each weighed by overlay.
        """
        r_p = self.r_p
        out = np.zeros((4, len(idx)))
        lo, hi = at[4 * idx], at[4 * idx + 4]
        parts = piece_parts(segs, lo, hi)
        tight = _tight_steps(segs, parts, len(idx), r_p)
        exact = np.flatnonzero(~tight)
        if len(exact):
            cuts = (None, self.target.boxes, self.field.boxes)  # the target and field: from their clips
            same = None if tight.any() else parts  # the parts of all the steps, or of fewer
            out[:3, exact] = swath_step_areas(segs, lo[exact], hi[exact], geoms, r_p, cuts, same)
            out[3, exact] = 2 * r_p * (hi[exact] - lo[exact])
        curved = np.flatnonzero(tight)
        if len(curved):
            swaths, thin = _chord_swaths(segs, at, idx[curved], [r_p, r_p - _THIN_M])
            full = shapely.area(swaths)
            for g, geom in enumerate(geoms):
                out[g, curved] = areas_within(swaths, geom, thin)
            out[3, curved] = full
        return out[0], out[1], out[2], out[3]
