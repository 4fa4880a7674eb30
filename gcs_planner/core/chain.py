"""Exact side choices for a row of interacting zones in time linear in the row: a Pareto front
along the chain (dynamic programming).

A detour round zones in s order (a cluster, see ``cluster``) is a chain: an r_z entry turn, each
kept zone's hugged circle on its side, a connector between consecutive kept zones (back to the
pass when there is room, else an r_z valley arc between same-side zones, else their tangent), and
an r_z exit turn. A zone may also be left out of the chain when the path clears it anyway (at
most ``MAX_SKIP`` in a row). Every piece depends only on its two neighbouring kept zones, so the
path's extra length and its area S are sums of terms over consecutive pairs; the front of
(extra length, S) is built zone by zone, keeping per state (previous kept zone and side, current
kept zone and side) only the labels no other label dominates. ``brute_force_front`` enumerates
every assignment of the same model and is there to prove the front equal (tests).

Frame: the pass's local (s along travel, t to the left), the pass on t = 0.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .cluster import Blocker, _line_turn, _valley_circle
from .obstacles import hugged_circle
from .segments import Arc, Line, Segment, _split_at_axis
from .traditional import DirectedCircle, arc_between, tangent_points

__all__ = ["ChainZone", "ChainPath", "pareto_front", "brute_force_front", "MAX_SKIP"]

MAX_SKIP = 2  # zones left out between two kept ones, at most
_EPS = 1e-9

# A piece list is acceptable when it clears every zone and stays in the flight area.
Accept = Callable[[Sequence[Segment]], bool]


@dataclass(frozen=True, slots=True)
class ChainZone:
    """A zone of the chain; ``sides`` it may be passed on (+1 left, -1 right)."""

    blocker: Blocker
    sides: tuple[int, ...] = (1, -1)


@dataclass(frozen=True, slots=True)
class ChainPath:
    """One member of the front: the path, its measures, and each zone's side (0 = left out)."""

    segments: tuple[Segment, ...]
    extra_length_m: float
    area_m2: float
    sides: tuple[int, ...]


def _area(pieces: Sequence[Segment]) -> float:
    """This stretch's share of the area between the path and the pass (additive along the path:
    each lobe's area is minus its Green sum when left of the pass, plus when right)."""
    total = 0.0
    for p in _split_at_axis(pieces):
        if isinstance(p, Line):
            y = 0.5 * (p.start[1] + p.end[1])
        else:
            y = p.center[1] + p.radius_m * math.sin(p.start_angle_rad + 0.5 * p.sweep_rad)
        total += -p.green() if y > 0.0 else p.green()
    return total


def _length(pieces: Sequence[Segment]) -> float:
    return sum(p.length_m for p in pieces)


@dataclass(frozen=True, slots=True)
class _Link:
    """Pieces from leaving one circle to joining the next (or the pass)."""

    leave: tuple[float, float] | None  # point where it leaves the previous circle (None: from the pass)
    pieces: tuple[Segment, ...]
    join: tuple[float, float] | None  # point where it joins the next circle (None: onto the pass)
    s_pass: float | None = None  # where it leaves or joins the pass, at the chain's ends


class _Model:
    """The pieces of the chain model, each computed once."""

    def __init__(self, zones: Sequence[ChainZone], rz: float, accept: Accept) -> None:
        self.zones = list(zones)
        self.rz = rz
        self.accept = accept
        self.lo = min(z.blocker.s_m - z.blocker.radius_m for z in zones)
        self.hi = max(z.blocker.s_m + z.blocker.radius_m for z in zones)
        self._hug: dict[tuple[int, int], DirectedCircle] = {}
        self._links: dict[tuple[int, int, int, int], _Link | None] = {}

    def hug(self, k: int, side: int) -> DirectedCircle:
        key = (k, side)
        if key not in self._hug:
            b = self.zones[k].blocker
            tc, rho = hugged_circle(b.t_m, b.radius_m, side, self.rz)
            self._hug[key] = DirectedCircle((b.s_m, tc), rho, -side)
        return self._hug[key]

    def link(self, j: int, sj: int, k: int, sk: int) -> _Link | None:
        """Connector from zone j (side sj) to zone k (side sk); j = -1: from the pass, k = n: onto it."""
        key = (j, sj, k, sk)
        if key not in self._links:
            self._links[key] = self._build(j, sj, k, sk)
        return self._links[key]

    def _build(self, j: int, sj: int, k: int, sk: int) -> _Link | None:
        rz = self.rz
        n = len(self.zones)
        if j < 0:  # entry turn off the pass, with the straight pass before it over the zones' reach
            h = self.hug(k, sk)
            turn = _line_turn(h, sk, rz, after=False)
            if turn is None:
                return None
            touch = _touch(turn, h)
            arc = arc_between(turn, (turn.center[0], 0.0), touch)
            pieces = tuple(p for p in (arc,) if p is not None)
            if (arc is not None and abs(arc.sweep_rad) > math.pi + _EPS) or not self._ok(
                pieces, (turn.center[0], 0.0), before=True
            ):
                return None
            return _Link(None, pieces, touch, turn.center[0])
        if k >= n:  # exit turn onto the pass
            h = self.hug(j, sj)
            turn = _line_turn(h, sj, rz, after=True)
            if turn is None:
                return None
            touch = _touch(h, turn)
            arc = arc_between(turn, touch, (turn.center[0], 0.0))
            pieces = tuple(p for p in (arc,) if p is not None)
            if (arc is not None and abs(arc.sweep_rad) > math.pi + _EPS) or not self._ok(
                pieces, (turn.center[0], 0.0), before=False
            ):
                return None
            return _Link(touch, pieces, None, turn.center[0])
        a, b = self.hug(j, sj), self.hug(k, sk)
        for build in (self._via_pass, self._via_valley, self._via_tangent):
            found = build(a, sj, b, sk)
            if found is not None and self.accept(found.pieces):
                return found
        return None

    def _ok(self, pieces: tuple[Segment, ...], on_pass: tuple[float, float], before: bool) -> bool:
        """Pieces of an end turn, with the straight pass out to the zones' reach, are acceptable."""
        s = on_pass[0]
        if before:
            straight = [Line((self.lo, 0.0), (s, 0.0))] if self.lo < s else []
            return self.accept([*straight, *pieces])
        straight = [Line((s, 0.0), (self.hi, 0.0))] if self.hi > s else []
        return self.accept([*pieces, *straight])

    def _via_pass(self, a: DirectedCircle, sa: int, b: DirectedCircle, sb: int) -> _Link | None:
        out_turn, in_turn = _line_turn(a, sa, self.rz, after=True), _line_turn(b, sb, self.rz, after=False)
        if out_turn is None or in_turn is None or out_turn.center[0] > in_turn.center[0] + _EPS:
            return None
        leave, join = _touch(a, out_turn), _touch(in_turn, b)
        p0, p1 = (out_turn.center[0], 0.0), (in_turn.center[0], 0.0)
        arcs = (arc_between(out_turn, leave, p0), arc_between(in_turn, p1, join))
        if any(x is not None and abs(x.sweep_rad) > math.pi + _EPS for x in arcs):
            return None
        mid = [Line(p0, p1)] if p1[0] - p0[0] > 1e-12 else []
        pieces = [x for x in (arcs[0], *mid, arcs[1]) if x is not None]
        return _Link(leave, tuple(pieces), join)

    def _via_valley(self, a: DirectedCircle, sa: int, b: DirectedCircle, sb: int) -> _Link | None:
        if sa != sb:
            return None
        valley = _valley_circle(a, b, sa, self.rz)
        if valley is None:
            return None
        leave, join = _touch(a, valley), _touch(valley, b)
        arc = arc_between(valley, leave, join)
        if arc is not None and abs(arc.sweep_rad) > math.pi + _EPS:
            return None
        return _Link(leave, tuple(p for p in (arc,) if p is not None), join)

    def _via_tangent(self, a: DirectedCircle, sa: int, b: DirectedCircle, sb: int) -> _Link | None:
        t = tangent_points(a, b)
        if t is None:
            return None
        leave, join = t
        line = Line(leave, join)
        return _Link(leave, (line,) if line.length_m > 1e-12 else (), join)

    def hug_arc(self, k: int, side: int, join: tuple[float, float], leave: tuple[float, float]) -> Arc | None | bool:
        """The arc on zone k's circle from where the path joins it to where it leaves; False if unacceptable."""
        arc = arc_between(self.hug(k, side), join, leave)
        if arc is not None and not self.accept([arc]):
            return False
        return arc


def _touch(a: DirectedCircle, b: DirectedCircle) -> tuple[float, float]:
    dx, dy = b.center[0] - a.center[0], b.center[1] - a.center[1]
    k = a.radius_m / math.hypot(dx, dy)
    return a.center[0] + k * dx, a.center[1] + k * dy


def _turn(turning: float, pieces: Sequence[Segment]) -> float | None:
    """Heading change after ``pieces``, or None if the path turns half a circle or more away from
    the pass direction anywhere along them (it would fold back or loop)."""
    for p in pieces:
        if isinstance(p, Arc):
            turning += p.sweep_rad
            if abs(turning) >= math.pi - 1e-6:
                return None
    return turning


@dataclass(frozen=True, slots=True)
class _Label:
    length: float  # path length so far, minus nothing yet (the pass length is taken off at the end)
    area: float
    turning: float  # heading change since the pass, rad
    pieces: tuple[Segment, ...]  # this step's pieces
    prev: _Label | None
    sides: tuple[tuple[int, int], ...]  # (zone, side) of this step's kept zone


class _Front:
    """Labels no other label dominates, kept sorted by length with strictly falling area."""

    def __init__(self) -> None:
        self.lengths: list[float] = []
        self.labels: list[_Label] = []

    def insert(self, lab: _Label) -> None:
        k = bisect.bisect_right(self.lengths, lab.length + 1e-9)
        if k > 0 and self.labels[k - 1].area <= lab.area + 1e-9:
            return  # a label no longer and no larger exists
        end = k
        while end < len(self.labels) and self.labels[end].area >= lab.area - 1e-9:
            end += 1
        # labels of (about) the same length but larger area go too
        start = k
        while start > 0 and self.lengths[start - 1] >= lab.length - 1e-9:
            start -= 1
        self.lengths[start:end] = [lab.length]
        self.labels[start:end] = [lab]


def pareto_front(zones: Sequence[ChainZone], turn_radius_m: float, accept: Accept) -> list[ChainPath]:
    """The (extra length, S) Pareto front over every chain through ``zones`` (in s order)."""
    m = _Model(zones, turn_radius_m, accept)
    n = len(zones)
    # at[k]: states (j, sj, sk) -> labels, for chains whose last kept zone is k (j = -1: the pass)
    at: list[dict[tuple[int, int, int], _Front]] = [{} for _ in range(n)]
    for k in range(min(n, MAX_SKIP + 1)):
        for sk in zones[k].sides:
            link = m.link(-1, 0, k, sk)
            turning = None if link is None else _turn(0.0, link.pieces)
            if link is not None and turning is not None:
                lab = _Label(
                    link.s_pass + _length(link.pieces),  # type: ignore[operator]
                    _area(link.pieces),
                    turning,
                    link.pieces,
                    None,
                    ((k, sk),),
                )
                at[k].setdefault((-1, 0, sk), _Front()).insert(lab)
    ends = _Front()
    for k in range(n):
        for (j, sj, sk), labels in at[k].items():
            join = m.link(j, sj, k, sk).join  # type: ignore[union-attr]
            for nxt in range(k + 1, min(n, k + MAX_SKIP + 1) + 1):
                for sn in zones[nxt].sides if nxt < n else (0,):
                    link = m.link(k, sk, nxt, sn)
                    if link is None:
                        continue
                    arc = m.hug_arc(k, sk, join, link.leave)  # type: ignore[arg-type]
                    if arc is False:
                        continue
                    pieces = ((arc,) if isinstance(arc, Arc) else ()) + link.pieces
                    step_len, step_area = _length(pieces), _area(pieces)
                    extra = -link.s_pass if nxt >= n else 0.0  # type: ignore[operator]
                    for lab in labels.labels:
                        turning = _turn(lab.turning, pieces)
                        if turning is None or (nxt >= n and abs(turning) > 1e-6):
                            continue
                        new = _Label(
                            lab.length + step_len + extra,
                            lab.area + step_area,
                            turning,
                            pieces,
                            lab,
                            ((nxt, sn),) if nxt < n else (),
                        )
                        (ends if nxt >= n else at[nxt].setdefault((k, sk, sn), _Front())).insert(new)
    return [_realise(lab, n) for lab in ends.labels]


def _realise(end: _Label, n: int) -> ChainPath:
    pieces: list[Segment] = []
    sides = [0] * n
    lab: _Label | None = end
    while lab is not None:
        pieces[:0] = lab.pieces
        for k, s in lab.sides:
            sides[k] = s
        lab = lab.prev
    return ChainPath(tuple(pieces), end.length, end.area, tuple(sides))


def brute_force_front(zones: Sequence[ChainZone], turn_radius_m: float, accept: Accept) -> list[ChainPath]:
    """The same front by enumerating every assignment (side or left out) of every zone: 3^n."""
    m = _Model(zones, turn_radius_m, accept)
    n = len(zones)
    front = _Front()
    for assign in itertools.product(*[(0, *z.sides) for z in zones]):
        kept = [(k, s) for k, s in enumerate(assign) if s != 0]
        if not kept:
            continue
        idx = [-1] + [k for k, _ in kept] + [n]
        if any(b - a - 1 > MAX_SKIP for a, b in zip(idx, idx[1:])):
            continue
        chain = [(-1, 0), *kept, (n, 0)]
        found = [m.link(a, sa, b, sb) for (a, sa), (b, sb) in zip(chain, chain[1:])]
        links = [lk for lk in found if lk is not None]
        if len(links) < len(found):
            continue
        pieces: list[Segment] = list(links[0].pieces)
        ok = True
        for i, (k, s) in enumerate(kept):
            arc = m.hug_arc(k, s, links[i].join, links[i + 1].leave)  # type: ignore[arg-type]
            if arc is False:
                ok = False
                break
            pieces += ([arc] if isinstance(arc, Arc) else []) + list(links[i + 1].pieces)
        if not ok:
            continue
        turning = _turn(0.0, pieces)
        if turning is None or abs(turning) > 1e-6:
            continue
        length = _length(pieces) + links[0].s_pass - links[-1].s_pass  # type: ignore[operator]
        front.insert(_Label(length, _area(pieces), 0.0, tuple(pieces), None, tuple(kept)))
    return [_realise(lab, n) for lab in front.labels]
