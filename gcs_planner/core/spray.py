"""Spray control: where the pump is on, and where its commands go given its latency.

``pass``: on from each pass's start to its end (the paper's behaviour). ``section``: along each
pass the boom (2 r_p, square to the track) is checked every ``step_m``; the pump is off where the
boom would put nothing new on the target (all of it outside the field, over zones, or on target
already sprayed by earlier passes). Beyond that, stretches where the boom puts less than half
its width on new target are switched off too, best ratio of waste avoided (overlap and outside)
to skip created first, while the extra skip stays within ``skip_budget`` of pass mode's skip.
Off-gaps shorter than ``min_spray_segment_m`` are bridged. Either way the pump is off over turns
and transits, and every switch is commanded ``pump_latency_s`` early (speed x latency before the
point where spray must start or stop), so the spray itself starts and stops at the planned points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .coverage import footprint
from .modes import SprayMode
from .route import Route, RouteSegment
from .segments import Arc, Segment, split_segment

__all__ = ["SprayControl", "apply_spray_control"]


@dataclass(frozen=True, slots=True)
class SprayControl:
    mode: str = "pass"  # pass | section
    pump_latency_s: float = 0.3
    min_spray_segment_m: float = 1.0
    step_m: float = 0.25
    useful_fraction: float = 0.001  # less new target than this share of the boom: nothing to spray
    skip_budget: float = 0.01  # section mode may leave this share more skip than pass mode, no more
    partial_fraction: float = 0.5  # stretches with less new target than this share are candidates

    def __post_init__(self) -> None:
        if self.mode not in tuple(SprayMode):
            raise ValueError(f"mode must be pass or section, got {self.mode!r}")
        if self.pump_latency_s < 0 or self.min_spray_segment_m < 0:
            raise ValueError("pump_latency_s and min_spray_segment_m must be >= 0")


def _pose_at(seg: Segment, d: float) -> tuple[float, float, float]:
    if isinstance(seg, Arc):
        a = seg.start_angle_rad + seg.turn_sign * d / seg.radius_m
        p = seg.point_at_angle(a)
        return p[0], p[1], a + seg.turn_sign * math.pi / 2
    t = d / seg.length_m
    h = seg.start_heading_rad
    return seg.start[0] + t * (seg.end[0] - seg.start[0]), seg.start[1] + t * (seg.end[1] - seg.start[1]), h


def _split_at(pieces: list[RouteSegment], cuts: list[float]) -> list[RouteSegment]:
    """``pieces`` cut at the route distances ``cuts`` (sorted)."""
    out: list[RouteSegment] = []
    start = 0.0
    k = 0
    for r in pieces:
        seg, at = r.segment, start
        end = start + seg.length_m
        while k < len(cuts) and cuts[k] <= at + 1e-9:
            k += 1
        while k < len(cuts) and cuts[k] < end - 1e-9:
            a, b = split_segment(seg, cuts[k] - at)
            out.append(replace(r, segment=a))
            seg, at = b, cuts[k]
            k += 1
        out.append(replace(r, segment=seg))
        start = end
    return out


def _on_runs(flags: np.ndarray, step: float, total: float, min_gap: float) -> list[tuple[float, float]]:
    """Sample flags (one per step, at its middle) -> (from, to) distances where the pump is on."""
    runs: list[list[float]] = []
    for i, on in enumerate(flags):
        if not on:
            continue
        lo, hi = i * step, min(total, (i + 1) * step)
        if runs and lo - runs[-1][1] < max(min_gap, 1e-9):
            runs[-1][1] = hi  # bridge a short gap
        else:
            runs.append([lo, hi])
    if runs:
        runs[0][0] = 0.0 if runs[0][0] < min_gap else runs[0][0]
        runs[-1][1] = total if total - runs[-1][1] < min_gap else runs[-1][1]
    return [(a, b) for a, b in runs]


def apply_spray_control(
    route: Route, field: BaseGeometry, target: BaseGeometry, spray_radius_m: float, control: SprayControl
) -> Route:
    """``route`` with its pieces cut where the spray switches, ``spraying`` and ``pump_on`` set."""
    shapely.prepare(target)
    shapely.prepare(field)
    pieces = [replace(r, spraying=False) if r.kind != "pass" else r for r in route.segments]
    # the passes as blocks of consecutive pieces
    blocks: list[tuple[int, int]] = []
    for i, r in enumerate(pieces):
        if r.kind == "pass" and (i == 0 or pieces[i - 1].kind != "pass" or pieces[i - 1].pass_index != r.pass_index):
            blocks.append((i, i))
        if r.kind == "pass":
            blocks[-1] = (blocks[-1][0], i + 1)
    starts = np.concatenate([[0.0], np.cumsum([r.segment.length_m for r in pieces])])
    physical: list[tuple[float, float]] = []  # route distances where spray is on
    done: list[BaseGeometry] = []  # the swaths sprayed so far, pass by pass
    budget = [0.0]
    if control.mode == "section":
        whole = shapely.union_all([footprint(r.segment, spray_radius_m) for r in pieces if r.kind == "pass"])
        budget[0] = control.skip_budget * target.difference(whole).area  # skip we may add, m^2
    for b0, b1 in blocks:
        total = float(starts[b1] - starts[b0])
        if control.mode == "pass":
            runs = [(0.0, total)]
        else:
            runs = _useful_runs(pieces[b0:b1], total, done, target, field, spray_radius_m, control, budget)
        for a, b in runs:
            physical.append((float(starts[b0]) + a, float(starts[b0]) + b))
        on_pieces = _pieces_between(pieces[b0:b1], runs)
        if on_pieces:
            done.append(shapely.union_all([footprint(s, spray_radius_m) for s in on_pieces]))
    speed = route.limits.speed_m_s
    lead = speed * control.pump_latency_s
    commands = sorted(
        [(max(0.0, a - lead), True) for a, _ in physical] + [(max(0.0, b - lead), False) for _, b in physical]
    )
    cuts = sorted({round(d, 9) for a, b in physical for d in (a, b)} | {round(d, 9) for d, _ in commands})
    cut = _split_at(pieces, [c for c in cuts if 0.0 < c < starts[-1]])
    out = []
    pos = 0.0
    state = False
    ci = 0
    for r in cut:
        mid = pos + r.segment.length_m / 2
        while ci < len(commands) and commands[ci][0] <= mid:
            state = commands[ci][1]
            ci += 1
        on = r.kind == "pass" and any(a <= mid <= b for a, b in physical)
        out.append(replace(r, spraying=on, pump_on=state))
        pos += r.segment.length_m
    return replace(route, segments=tuple(out))


def _area_within(swaths: np.ndarray, thin: np.ndarray, geom: BaseGeometry, full: np.ndarray) -> np.ndarray:
    """Area of each swath inside ``geom``; the (many) swaths wholly inside skip the intersection."""
    shapely.prepare(geom)
    inside = shapely.contains(geom, thin)
    out = full.copy()
    rest = ~inside
    if rest.any():
        out[rest] = shapely.area(shapely.intersection(swaths[rest], geom))
    return out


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


def _useful_runs(
    block: list[RouteSegment],
    total: float,
    done: list[BaseGeometry],
    target: BaseGeometry,
    field: BaseGeometry,
    r_p: float,
    control: SprayControl,
    budget: list[float],
) -> list[tuple[float, float]]:
    """On-runs (block distances) of one pass: each ``step_m`` piece's swath is weighed exactly."""
    n = max(1, math.ceil(total / control.step_m))
    step = total / n
    # the route along the pass at quarter steps: each step's piece of path, as a short polyline
    at = np.linspace(0.0, total, 4 * n + 1)
    pts = []
    seg_start, k = 0.0, 0
    for d in at:
        while k < len(block) - 1 and d > seg_start + block[k].segment.length_m:
            seg_start += block[k].segment.length_m
            k += 1
        x, y, _ = _pose_at(block[k].segment, min(max(d - seg_start, 0.0), block[k].segment.length_m))
        pts.append((x, y))
    p = np.asarray(pts)
    lines = shapely.linestrings(np.stack([p[4 * i : 4 * i + 5] for i in range(n)]))
    swaths = shapely.buffer(lines, r_p, cap_style="flat", quad_segs=8)
    # work on the pass's own neighbourhood: intersections with the whole field's geometry are slow
    x0, y0 = p.min(axis=0) - (r_p + 1.0)
    x1, y1 = p.max(axis=0) + (r_p + 1.0)
    near = shapely.box(x0, y0, x1, y1)
    target, field = (shapely.intersection(g, near) for g in (target, field))
    earlier = [g for g in done if g.intersects(near)]  # only neighbouring passes can have sprayed here
    remaining = target.difference(shapely.union_all(earlier)) if earlier else target
    full = shapely.area(swaths)
    # a millimetre narrower for the containment test: neighbouring swaths share their edges exactly
    thin = shapely.buffer(lines, r_p - 1e-3, cap_style="flat", quad_segs=8)
    useful = _area_within(swaths, thin, remaining, full)
    on_target = _area_within(swaths, thin, target, full)
    # what spraying here wastes: a second layer on target, and spray outside the field
    waste = (on_target - useful) + (full - _area_within(swaths, thin, field, full))
    cell = 2 * r_p * step
    flags = useful > control.useful_fraction * cell
    # stretches worth switching off although they would leave a little skip
    weak = flags & (useful < control.partial_fraction * cell)
    runs, i = [], 0
    while i < n:
        if weak[i]:
            j = i
            while j < n and weak[j]:
                j += 1
            cost, gain = float(useful[i:j].sum()), float(waste[i:j].sum())
            if gain > 0:
                runs.append((gain / max(cost, 1e-12), cost, i, j))
            i = j
        else:
            i += 1
    for _, cost, i, j in sorted(runs, reverse=True):
        if cost <= budget[0]:
            flags[i:j] = False
            budget[0] -= cost
    return _on_runs(flags, step, total, control.min_spray_segment_m)
