"""Analytic path pieces (straight lines and circular arcs) in local metres."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Line",
    "Arc",
    "Segment",
    "path_length",
    "sample_path",
    "samples_of",
    "arc_step_rad",
    "signed_green_area",
    "area_between_path_and_axis",
    "min_distance_to_point",
    "line_distances",
    "distances",
    "bounds",
    "swath_box",
    "swath_bounds",
    "split_segment",
    "points_along",
    "reversed_segments",
]


_TWO_PI = 2 * math.pi
# due east, north, west and south: the angle and its unit vector
_AXES = ((0.0, 1.0, 0.0), (0.5 * math.pi, 0.0, 1.0), (math.pi, -1.0, 0.0), (1.5 * math.pi, 0.0, -1.0))


@dataclass(frozen=True, slots=True)
class Line:
    """A straight segment from ``start`` to ``end`` (metres)."""

    start: tuple[float, float]
    end: tuple[float, float]
    # computed once: spray control and the pace ask for it tens of thousands of times (a field,
    # so ``dataclasses.fields`` and ``asdict`` list it too; not compared, not an argument)
    length_m: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "length_m", math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def start_heading_rad(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @property
    def end_heading_rad(self) -> float:
        return self.start_heading_rad

    def green(self) -> float:
        """Half the line integral of (x dy - y dx): this piece's share of an enclosed area."""
        (x0, y0), (x1, y1) = self.start, self.end
        return 0.5 * (x0 * y1 - x1 * y0)

    def sample(self, chord_tol_m: float) -> np.ndarray:
        """Points along the segment, start included, end excluded (a line needs no inner points)."""
        return np.array([self.start], dtype=float)

    def distance_to(self, p: tuple[float, float]) -> float:
        """Euclidean distance from ``p`` to the closest point of the segment."""
        (x0, y0), (x1, y1) = self.start, self.end
        dx, dy = x1 - x0, y1 - y0
        den = dx * dx + dy * dy
        t = 0.0 if den == 0.0 else max(0.0, min(1.0, ((p[0] - x0) * dx + (p[1] - y0) * dy) / den))
        return math.hypot(x0 + t * dx - p[0], y0 + t * dy - p[1])

    def transformed(self, origin: tuple[float, float], u: tuple[float, float]) -> Line:
        """This line mapped from a frame with axis ``u`` at ``origin`` to the parent frame."""
        return Line(_to_parent(self.start, origin, u), _to_parent(self.end, origin, u))


@dataclass(frozen=True, slots=True)
class Arc:
    """A circular arc: centre, radius, start angle and signed sweep (positive = counter-clockwise)."""

    center: tuple[float, float]
    radius_m: float
    start_angle_rad: float
    sweep_rad: float
    # End points and length, computed once: clearance checks, spray control and the pace ask
    # for them many times (as ``Line.length_m``).
    start: tuple[float, float] = field(init=False, repr=False, compare=False)
    end: tuple[float, float] = field(init=False, repr=False, compare=False)
    length_m: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise ValueError(f"radius_m must be > 0, got {self.radius_m!r}")
        object.__setattr__(self, "start", self.point_at_angle(self.start_angle_rad))
        object.__setattr__(self, "end", self.point_at_angle(self.start_angle_rad + self.sweep_rad))
        object.__setattr__(self, "length_m", self.radius_m * abs(self.sweep_rad))

    @property
    def end_angle_rad(self) -> float:
        return self.start_angle_rad + self.sweep_rad

    def point_at_angle(self, angle_rad: float) -> tuple[float, float]:
        return (
            self.center[0] + self.radius_m * math.cos(angle_rad),
            self.center[1] + self.radius_m * math.sin(angle_rad),
        )

    @property
    def turn_sign(self) -> int:
        """+1 for a left (counter-clockwise) turn, -1 for a right turn."""
        return 1 if self.sweep_rad >= 0.0 else -1

    @property
    def start_heading_rad(self) -> float:
        return self.start_angle_rad + self.turn_sign * math.pi / 2

    @property
    def end_heading_rad(self) -> float:
        return self.end_angle_rad + self.turn_sign * math.pi / 2

    def green(self) -> float:
        """Half the line integral of (x dy - y dx) along the arc (exact)."""
        r, (cx, cy) = self.radius_m, self.center
        a0, a1 = self.start_angle_rad, self.end_angle_rad
        return 0.5 * (
            r * r * self.sweep_rad + r * (cx * (math.sin(a1) - math.sin(a0)) - cy * (math.cos(a1) - math.cos(a0)))
        )

    def sample_count(self, chord_tol_m: float) -> int:
        """How many points ``sample`` gives (at least one: the start)."""
        return max(1, math.ceil(abs(self.sweep_rad) / arc_step_rad(self.radius_m, chord_tol_m)))

    def sample(self, chord_tol_m: float) -> np.ndarray:
        """Points on the arc with sagitta <= ``chord_tol_m``; start included, end excluded."""
        n = self.sample_count(chord_tol_m)
        angles = self.start_angle_rad + self.sweep_rad * np.arange(n) / n
        return np.column_stack(
            (self.center[0] + self.radius_m * np.cos(angles), self.center[1] + self.radius_m * np.sin(angles))
        )

    def contains_angle(self, angle_rad: float) -> bool:
        """True when the direction ``angle_rad`` from the centre falls within the swept range."""
        rel = (angle_rad - self.start_angle_rad) * self.turn_sign
        rel %= 2 * math.pi
        return rel <= abs(self.sweep_rad) + 1e-12

    def distance_to(self, p: tuple[float, float]) -> float:
        """Euclidean distance from ``p`` to the closest point of the arc."""
        # contains_angle inlined: route conversion asks this for every arc and zone
        px, py = p
        dx, dy = px - self.center[0], py - self.center[1]
        dc = math.hypot(dx, dy)
        if dc > 0.0:
            sweep = self.sweep_rad
            rel = (math.atan2(dy, dx) - self.start_angle_rad) * (1 if sweep >= 0.0 else -1)
            if rel % _TWO_PI <= abs(sweep) + 1e-12:
                return abs(dc - self.radius_m)
        s, e = self.start, self.end
        return min(math.hypot(px - s[0], py - s[1]), math.hypot(px - e[0], py - e[1]))

    def transformed(self, origin: tuple[float, float], u: tuple[float, float]) -> Arc:
        """This arc mapped from a frame with axis ``u`` at ``origin`` to the parent frame."""
        rot = math.atan2(u[1], u[0])
        return Arc(_to_parent(self.center, origin, u), self.radius_m, self.start_angle_rad + rot, self.sweep_rad)


Segment = Line | Arc


def _to_parent(p: tuple[float, float], origin: tuple[float, float], u: tuple[float, float]) -> tuple[float, float]:
    # local (s, t) -> parent: origin + s * u + t * n, with n = u rotated +90 degrees
    return (origin[0] + p[0] * u[0] - p[1] * u[1], origin[1] + p[0] * u[1] + p[1] * u[0])


def arc_step_rad(radius_m: float, chord_tol_m: float) -> float:
    """Largest angular step whose chord stays within ``chord_tol_m`` of an arc of ``radius_m``."""
    if chord_tol_m <= 0.0:
        raise ValueError(f"chord_tol_m must be > 0, got {chord_tol_m!r}")
    if chord_tol_m >= radius_m:
        return math.pi
    return 2.0 * math.acos(1.0 - chord_tol_m / radius_m)


def path_length(segments: Sequence[Segment]) -> float:
    """Total length of ``segments`` in metres."""
    return sum(seg.length_m for seg in segments)


def sample_path(segments: Sequence[Segment], chord_tol_m: float) -> np.ndarray:
    """An (N, 2) polyline through ``segments`` whose chords deviate <= ``chord_tol_m`` from them."""
    return samples_of(segments, chord_tol_m)[0]


def samples_of(segments: Sequence[Segment], chord_tol_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``sample_path``'s points, found for all the segments at once, and how many of them each
    segment gives: its own ``sample``'s points, to the bit, so ``len(points) == counts.sum() + 1``
    (the path's end comes last)."""
    if not segments:
        return np.empty((0, 2)), np.zeros(0, dtype=int)
    is_arc = [isinstance(seg, Arc) for seg in segments]
    arcs = [seg for seg in segments if isinstance(seg, Arc)]
    n = np.array([a.sample_count(chord_tol_m) for a in arcs], dtype=int)
    counts = np.ones(len(segments), dtype=int)
    counts[is_arc] = n
    first = np.cumsum(counts) - counts  # each segment's first point
    out = np.empty((int(counts.sum()) + 1, 2))
    if arcs:
        of = np.repeat(np.arange(len(arcs)), n)  # each arc point's arc
        step = np.arange(len(of)) - np.repeat(np.cumsum(n) - n, n)  # and its place on it
        start = np.array([a.start_angle_rad for a in arcs])
        sweep = np.array([a.sweep_rad for a in arcs])
        radius = np.array([a.radius_m for a in arcs])
        centre = np.array([a.center for a in arcs])
        angles = start[of] + sweep[of] * step / n[of]  # as ``Arc.sample`` takes them
        rows = first[is_arc][of] + step
        out[rows, 0] = centre[of, 0] + radius[of] * np.cos(angles)
        out[rows, 1] = centre[of, 1] + radius[of] * np.sin(angles)
    lines = [k for k, arc in enumerate(is_arc) if not arc]
    if lines:
        out[first[lines]] = [segments[k].start for k in lines]
    out[-1] = segments[-1].end
    return out, counts


def signed_green_area(segments: Sequence[Segment]) -> float:
    """Sum of the pieces' Green contributions (signed area once the path is closed)."""
    return sum(seg.green() for seg in segments)


def area_between_path_and_axis(segments: Sequence[Segment]) -> float:
    """Exact area between a path and the line y = 0 it starts and ends on.

    The path is split where it crosses y = 0; each lobe contributes the absolute value of its
    enclosed (Green) area, so a path weaving across the line does not cancel itself out.
    """
    total = 0.0
    lobe = 0.0
    for piece in _split_at_axis(segments):
        lobe += piece.green()
        if abs(piece.end[1]) < 1e-12:
            total += abs(lobe)
            lobe = 0.0
    return total + abs(lobe)


def _split_at_axis(segments: Sequence[Segment]) -> list[Segment]:
    out: list[Segment] = []
    for seg in segments:
        if isinstance(seg, Line):
            (x0, y0), (x1, y1) = seg.start, seg.end
            if y0 * y1 < 0.0:
                t = y0 / (y0 - y1)
                cut = (x0 + t * (x1 - x0), 0.0)
                out += [Line(seg.start, cut), Line(cut, seg.end)]
            else:
                out.append(seg)
            continue
        out += _split_arc_at_axis(seg)
    return out


def _split_arc_at_axis(arc: Arc) -> list[Segment]:
    cy, r = arc.center[1], arc.radius_m
    if abs(cy) >= r:
        return [arc]
    base = math.asin(-cy / r)  # angles where the circle meets y = 0
    cuts = []
    for a in (base, math.pi - base):
        rel = ((a - arc.start_angle_rad) * arc.turn_sign) % (2 * math.pi)
        if 1e-12 < rel < abs(arc.sweep_rad) - 1e-12:
            cuts.append(rel)
    cuts.sort()
    pieces: list[Segment] = []
    done = 0.0
    for rel in cuts + [abs(arc.sweep_rad)]:
        pieces.append(Arc(arc.center, r, arc.start_angle_rad + arc.turn_sign * done, arc.turn_sign * (rel - done)))
        done = rel
    return pieces


def bounds(segments: Sequence[Segment]) -> tuple[float, float, float, float]:
    """A box (xmin, ymin, xmax, ymax) containing ``segments`` (arcs by their whole circle)."""
    xs: list[float] = []
    ys: list[float] = []
    for seg in segments:
        if isinstance(seg, Arc):
            (cx, cy), r = seg.center, seg.radius_m
            xs += [cx - r, cx + r]
            ys += [cy - r, cy + r]
        else:
            xs += [seg.start[0], seg.end[0]]
            ys += [seg.start[1], seg.end[1]]
    return min(xs), min(ys), max(xs), max(ys)


def swath_box(seg: Segment, half_width_m: float) -> tuple[float, float, float, float]:
    """A box (xmin, ymin, xmax, ymax) holding the swath of ``seg`` (``half_width_m`` each side,
    square to the track): a line's ends grown by the half width; an arc's annular sector by its
    corners and the outer circle's points due east, north, west and south that it sweeps past;
    an arc tighter than the half width (its swath folds over the centre) by its outer circle,
    which holds too what a boom swept along its chords covers."""
    w = half_width_m
    if isinstance(seg, Line):
        (x0, y0), (x1, y1) = seg.start, seg.end
        return (min(x0, x1) - w, min(y0, y1) - w, max(x0, x1) + w, max(y0, y1) + w)
    (cx, cy), r, a0, sweep = seg.center, seg.radius_m, seg.start_angle_rad, seg.sweep_rad
    outer = r + w
    if r < w:
        return (cx - outer, cy - outer, cx + outer, cy + outer)
    c0, s0, c1, s1 = math.cos(a0), math.sin(a0), math.cos(a0 + sweep), math.sin(a0 + sweep)
    xs = [outer * c0, outer * c1, (r - w) * c0, (r - w) * c1]
    ys = [outer * s0, outer * s1, (r - w) * s0, (r - w) * s1]
    for axis, ux, uy in _AXES:
        if seg.contains_angle(axis):
            xs.append(outer * ux)
            ys.append(outer * uy)
    return (cx + min(xs), cy + min(ys), cx + max(xs), cy + max(ys))


def swath_bounds(
    segments: Sequence[Segment], half_width_m: float, margin_m: float = 0.0
) -> tuple[float, float, float, float]:
    """A box holding the swaths of all ``segments`` (at least one; ``swath_box`` of each), grown
    by ``margin_m``."""
    x0, y0, x1, y1 = zip(*(swath_box(seg, half_width_m) for seg in segments))
    return (min(x0) - margin_m, min(y0) - margin_m, max(x1) + margin_m, max(y1) + margin_m)


def min_distance_to_point(segments: Sequence[Segment], p: tuple[float, float]) -> float:
    """Smallest distance from ``p`` to any of ``segments``."""
    return min(seg.distance_to(p) for seg in segments)


def line_distances(ends: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(M, S) distances from ``points`` (M, 2) to the lines ``ends`` (S, 4: x0, y0, x1, y1),
    ``Line.distance_to`` over arrays (the same operations)."""
    px, py = points[:, 0:1], points[:, 1:2]
    x0, y0, x1, y1 = ends.T
    dx, dy = x1 - x0, y1 - y0
    den = dx * dx + dy * dy
    t = np.clip(((px - x0) * dx + (py - y0) * dy) / np.where(den > 0.0, den, 1.0), 0.0, 1.0)
    out: np.ndarray = np.hypot(x0 + t * dx - px, y0 + t * dy - py)
    return out


def distances(segments: Sequence[Segment], points: np.ndarray) -> np.ndarray:
    """(M, S) distances from ``points`` (M, 2) to each of ``segments``: ``distance_to`` over arrays."""
    out = np.empty((len(points), len(segments)))
    lines = [i for i, s in enumerate(segments) if not isinstance(s, Arc)]
    if lines:
        out[:, lines] = line_distances(np.array([(*segments[i].start, *segments[i].end) for i in lines]), points)
    arcs = [s for s in segments if isinstance(s, Arc)]
    if arcs:
        c = np.array([a.center for a in arcs], dtype=float)
        r = np.array([a.radius_m for a in arcs])
        a0 = np.array([a.start_angle_rad for a in arcs])
        sweep = np.array([a.sweep_rad for a in arcs])
        rel = points[:, None, :] - c[None]
        dc = np.hypot(rel[..., 0], rel[..., 1])
        angle = (np.arctan2(rel[..., 1], rel[..., 0]) - a0) * np.where(sweep >= 0.0, 1.0, -1.0)
        inside = (dc > 0.0) & (np.mod(angle, _TWO_PI) <= np.abs(sweep) + 1e-12)
        ends = [np.array(e, dtype=float) for e in ([a.start for a in arcs], [a.end for a in arcs])]
        to_end = np.minimum(*(np.hypot(*np.moveaxis(points[:, None, :] - e[None], -1, 0)) for e in ends))
        out[:, [i for i, s in enumerate(segments) if isinstance(s, Arc)]] = np.where(inside, np.abs(dc - r), to_end)
    return out


def split_segment(seg: Segment, at_m: float) -> tuple[Segment, Segment]:
    """``seg`` cut ``at_m`` metres from its start (0 < at_m < length)."""
    if not 0.0 < at_m < seg.length_m:
        raise ValueError(f"at_m must be within (0, {seg.length_m}), got {at_m!r}")
    if isinstance(seg, Line):
        t = at_m / seg.length_m
        mid = (seg.start[0] + t * (seg.end[0] - seg.start[0]), seg.start[1] + t * (seg.end[1] - seg.start[1]))
        return Line(seg.start, mid), Line(mid, seg.end)
    a = seg.turn_sign * at_m / seg.radius_m
    return (
        Arc(seg.center, seg.radius_m, seg.start_angle_rad, a),
        Arc(seg.center, seg.radius_m, seg.start_angle_rad + a, seg.sweep_rad - a),
    )


def points_along(segments: Sequence[Segment], d_m: np.ndarray) -> np.ndarray:
    """(N, 2) points at the path distances ``d_m`` along ``segments`` (numpy over all of them).

    A distance on a joint belongs to the piece it ends; distances beyond the ends are clamped.
    """
    d = np.asarray(d_m, dtype=float)
    lengths = np.array([seg.length_m for seg in segments])
    ends = np.cumsum(lengths)
    starts = np.concatenate(([0.0], ends[:-1]))
    k = np.minimum(np.searchsorted(ends, d, side="left"), len(segments) - 1)
    local = np.clip(d - starts[k], 0.0, lengths[k])
    out = np.empty((len(d), 2))
    for i in np.flatnonzero(np.bincount(k, minlength=len(segments))).tolist():  # the pieces holding a distance
        seg, m = segments[i], k == i
        if isinstance(seg, Arc):
            a = seg.start_angle_rad + seg.turn_sign * local[m] / seg.radius_m
            out[m, 0] = seg.center[0] + seg.radius_m * np.cos(a)
            out[m, 1] = seg.center[1] + seg.radius_m * np.sin(a)
        else:
            t = local[m] / lengths[i] if lengths[i] > 0.0 else np.zeros(int(m.sum()))
            out[m, 0] = seg.start[0] + t * (seg.end[0] - seg.start[0])
            out[m, 1] = seg.start[1] + t * (seg.end[1] - seg.start[1])
    return out


def reversed_segments(segs: Sequence[Segment]) -> list[Segment]:
    """The same path flown the other way: pieces in reverse order, each one reversed."""
    return [
        Line(sg.end, sg.start)
        if isinstance(sg, Line)
        else Arc(sg.center, sg.radius_m, sg.start_angle_rad + sg.sweep_rad, -sg.sweep_rad)
        for sg in reversed(segs)
    ]
