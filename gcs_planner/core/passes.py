"""Pre-planned spray passes: the field clipped by parallel swath centre lines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = [
    "Pass",
    "generate_passes",
    "line_offsets",
    "inset_span",
    "pass_axes",
    "lines_of",
    "fly_lines",
    "boustrophedon",
    "MIN_LAST_GAP_FRACTION",
]

MIN_LAST_GAP_FRACTION = 0.05  # no swath line closer than this share of a swath to its neighbour


@dataclass(frozen=True, slots=True)
class Pass:
    """One pass in flight direction: a straight swath centre line from ``start`` to ``end``.

    ``line_index`` numbers the swath lines across the field; a non-convex field may cut one line
    into several passes.
    """

    index: int
    line_index: int
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length_m(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction(self) -> tuple[float, float]:
        """Unit vector of travel."""
        n = self.length_m
        return ((self.end[0] - self.start[0]) / n, (self.end[1] - self.start[1]) / n)

    def reversed(self) -> Pass:
        """The same pass flown the other way."""
        return Pass(self.index, self.line_index, self.end, self.start)

    def to_local(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) ENU points -> (N, 2) (s along travel, t to the left of travel)."""
        ux, uy = self.direction
        d = np.asarray(xy, dtype=float) - np.asarray(self.start)
        return np.column_stack((d[:, 0] * ux + d[:, 1] * uy, -d[:, 0] * uy + d[:, 1] * ux))


def pass_axes(pass_angle_rad: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(u, n): unit vector along the passes and the unit normal to their left."""
    # Snap the float noise of cos(pi / 2) and friends, so axis-aligned passes get exact coordinates.
    u = tuple(0.0 if abs(c) < 1e-15 else c for c in (math.cos(pass_angle_rad), math.sin(pass_angle_rad)))
    return (u[0], u[1]), (-u[1], u[0])


def generate_passes(
    field: Polygon,
    pass_angle_rad: float,
    swath_width_m: float,
    min_pass_length_m: float = 1e-6,
    *,
    spacing_m: float | None = None,
    edge_inset_m: float | None = None,
) -> list[Pass]:
    """Swath centre lines across ``field``, ``spacing_m`` apart, all oriented along the pass direction.

    ``spacing_m`` defaults to the swath (no overlap); a swath overlap puts the lines closer.
    The first line lies ``edge_inset_m`` (default half a swath) inside the field's edge on the
    right of the pass direction (the west edge for passes heading north, as in the paper). When
    the width is not a whole number of spacings, the last line is moved back to the same inset
    from the far edge, so no strip is left unsprayed (the last two swaths overlap instead), unless
    it would come closer than ``MIN_LAST_GAP_FRACTION`` of a spacing to its neighbour (see
    ``line_offsets``). Lines that the field cuts into several pieces give one pass per piece,
    ordered along the line. Directions alternate pass by pass.
    """
    if not swath_width_m > 0.0:
        raise ValueError(f"swath_width_m must be > 0, got {swath_width_m!r}")
    spacing = swath_width_m if spacing_m is None else spacing_m
    if not spacing > 0.0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m!r}")
    u, left = pass_axes(pass_angle_rad)
    n = (-left[0], -left[1])  # lines are numbered from the right-hand edge: x = r_p first at 90 deg
    coords = np.asarray(field.exterior.coords)
    lateral = coords @ np.asarray(n)
    along = coords @ np.asarray(u)
    offsets = line_offsets(
        *inset_span(float(lateral.min()), float(lateral.max()), swath_width_m, spacing, edge_inset_m)
    )
    s_lo, s_hi = float(along.min()) - 1.0, float(along.max()) + 1.0
    passes: list[Pass] = []
    for line_index, t in enumerate(offsets):
        a = (s_lo * u[0] + t * n[0], s_lo * u[1] + t * n[1])
        b = (s_hi * u[0] + t * n[0], s_hi * u[1] + t * n[1])
        for p0, p1 in _line_pieces(field.intersection(LineString([a, b])), u):
            if math.hypot(p1[0] - p0[0], p1[1] - p0[1]) >= min_pass_length_m:
                passes.append(Pass(len(passes), line_index, p0, p1))
    return passes


def line_offsets(t_min: float, t_max: float, swath_width_m: float) -> list[float]:
    """Lateral positions of the swath lines across a field spanning ``[t_min, t_max]``.

    Lines are a swath apart from half a swath inside ``t_min``. When the width is not a whole
    number of swaths, one more line half a swath inside ``t_max`` closes the strip left over,
    unless that strip is narrower than ``MIN_LAST_GAP_FRACTION`` of a swath: a line that close to
    its neighbour would double the spray there for almost nothing, so the whole swaths are
    centred instead, leaving half that strip at each edge.

    >>> [round(t, 6) for t in line_offsets(0.0, 12.01, 6.0)]  # a hair over two swaths: two lines, centred
    [3.005, 9.005]
    >>> line_offsets(0.0, 13.0, 6.0)  # a 1 m strip left: a third line, overlapping
    [3.0, 9.0, 10.0]
    """
    width = t_max - t_min
    half = swath_width_m / 2.0
    if width <= swath_width_m:
        return [t_min + width / 2.0]
    whole = math.floor(width / swath_width_m + 1e-9)
    left = width - whole * swath_width_m
    if left <= 1e-9 * swath_width_m or left >= MIN_LAST_GAP_FRACTION * swath_width_m:
        count = whole if left <= 1e-9 * swath_width_m else whole + 1
        return [min(t_min + half + k * swath_width_m, t_max - half) for k in range(count)]
    return [t_min + left / 2.0 + half + k * swath_width_m for k in range(whole)]


def inset_span(
    t_min: float, t_max: float, swath_width_m: float, spacing_m: float, edge_inset_m: float | None = None
) -> tuple[float, float, float]:
    """The span and step ``line_offsets`` takes to put the outer lines ``edge_inset_m`` (default half
    a swath) inside ``[t_min, t_max]`` with lines ``spacing_m`` apart.

    With the default inset and no overlap (spacing = swath) the span is ``[t_min, t_max]`` itself,
    exactly (``swath / 2 - swath / 2`` is 0.0 in floating point).
    """
    inset = swath_width_m / 2.0 if edge_inset_m is None else edge_inset_m
    pad = inset - spacing_m / 2.0
    return t_min + pad, t_max - pad, spacing_m


def lines_of(passes: list[Pass]) -> list[list[Pass]]:
    """Passes grouped by swath line, lines in order across the field, pieces along the line."""
    out: dict[int, list[Pass]] = {}
    for p in passes:
        out.setdefault(p.line_index, []).append(p)
    return [out[k] for k in sorted(out)]


def fly_lines(lines: list[list[Pass]], order: list[int], first_forward: bool = True) -> list[Pass]:
    """Directed passes flying the lines in ``order`` (positions in ``lines``), alternating direction.

    The pieces of a line are flown one after the other in its direction of travel.
    """
    out: list[Pass] = []
    forward = first_forward
    for k in order:
        pieces = lines[k] if forward else [p.reversed() for p in reversed(lines[k])]
        out += pieces
        forward = not forward
    return out


def boustrophedon(passes: list[Pass]) -> list[Pass]:
    """The adjacent ("II"-shaped) order: line after line, directions alternating."""
    lines = lines_of(passes)
    return fly_lines(lines, list(range(len(lines))))


def _line_pieces(geom: BaseGeometry, u: tuple[float, float]) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The straight pieces of an intersection, each oriented along ``u``, sorted along ``u``."""
    pieces = []
    for part in shapely.get_parts(geom):
        if not isinstance(part, LineString) or part.length == 0.0:
            continue
        cs = np.asarray(part.coords)
        key = cs @ np.asarray(u)
        p0, p1 = cs[int(np.argmin(key))], cs[int(np.argmax(key))]
        pieces.append(((float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1]))))
    pieces.sort(key=lambda pq: pq[0][0] * u[0] + pq[0][1] * u[1])
    return pieces
