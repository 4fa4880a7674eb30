"""Polygon zones cut out of the passes like a field edge, and the pieces flown cell by cell.

A polygon zone that spans several passes (a ditch, a building, a pond) is not detoured pass by
pass: the swath lines are clipped by the field less its outline, with each piece ending far
enough before the outline for the end-of-pass turn to stay clear of it. The pieces are then
grouped into cells (a boustrophedon decomposition: runs of consecutive lines whose pieces stay
one-to-one adjacent), each cell is flown with the turning strategy's line order, and the cells
are joined by the route's clear connections. Compact polygon zones across one or two passes
keep the circle detour of their enclosing circle (see ``cut_zone_indices``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from .dubins import dubins_shortest
from .obstacles import Zone
from .passes import Pass, fly_lines, generate_passes, inset_span, line_offsets, lines_of, pass_axes
from .segments import Segment, path_length
from .turns import line_order, skip_step

__all__ = [
    "CUT_MAX_SWATHS",
    "CUT_MIN_FILL",
    "END_SLACK_M",
    "cut_zone_indices",
    "along_sweep",
    "turn_reach",
    "field_passes",
    "cells_of",
    "ordered_passes",
]

CUT_MAX_SWATHS = 2.0  # a polygon zone whose enclosing circle is wider than this many swaths is cut
CUT_MIN_FILL = 0.5  # ... and so is one that fills less than this share of its enclosing circle
# Pass ends stay this much further from a cut outline than the turn reaches: the densified turn
# (a polygon circumscribing the arcs, within the chord tolerance) bulges that little outwards.
END_SLACK_M = 0.25
_TRIED_TURNS = 8  # nearest cell entries tried as a direct turn
HOP_PENALTY_M = 200.0  # cell order: what entering or leaving a cell at a cut outline counts as, in metres of hop
_MIN_PIECE_M = 1e-6


def cut_zone_indices(zones: Sequence[Zone], spray_radius_m: float) -> frozenset[int]:
    """The polygon zones cut out of the passes (the others are detoured as circles).

    A polygon zone is detoured by its enclosing circle only when that circle spans at most
    ``CUT_MAX_SWATHS`` swaths and the outline fills at least ``CUT_MIN_FILL`` of it: there the
    circle costs little sprayable area. Every other polygon zone (long, thin, L-shaped, big) is cut.
    """
    swath = 2.0 * spray_radius_m
    out = []
    for i, z in enumerate(zones):
        if z.outline is None:
            continue
        fill = Polygon(z.outline).area / (math.pi * z.radius_m**2)
        if 2.0 * z.radius_m > CUT_MAX_SWATHS * swath or fill < CUT_MIN_FILL:
            out.append(i)
    return frozenset(out)


def along_sweep(poly: Polygon, u: tuple[float, float], reach_m: float) -> BaseGeometry:
    """``poly`` swept ``reach_m`` both ways along ``u``: its Minkowski sum with that segment.

    The two shifted copies and the parallelogram each edge sweeps cover it exactly (a point of the
    sum not in either copy has the polygon's boundary somewhere on its segment).
    """
    vx, vy = u[0] * reach_m, u[1] * reach_m
    ring = np.asarray(poly.exterior.coords)
    a, b = ring[:-1], ring[1:]
    quads = np.stack([a - (vx, vy), b - (vx, vy), b + (vx, vy), a + (vx, vy)], axis=1)
    parts = list(shapely.polygons(quads)) + [
        shapely.affinity.translate(poly, -vx, -vy),
        shapely.affinity.translate(poly, vx, vy),
    ]
    return shapely.union_all([shapely.make_valid(p) for p in parts])


def turn_reach(spray_radius_m: float, turn_radius_m: float) -> tuple[float, float]:
    """How far an end-of-pass turn reaches beyond the pass end (m, along) and beyond the two
    lines it joins (m, across): the widest of the adjacent turn and the skip-row turn at r_z."""
    swath = 2.0 * spray_radius_m
    ahead = across = 0.0
    for gap in {swath, skip_step(spray_radius_m, turn_radius_m) * swath}:
        pts = np.concatenate(
            [s.sample(1e-3) for s in dubins_shortest((0.0, 0.0, 0.0), (0.0, gap, math.pi), turn_radius_m).segments()]
        )
        ahead = max(ahead, float(pts[:, 0].max()))
        across = max(across, float(-pts[:, 1].min()), float(pts[:, 1].max()) - gap)
    return max(ahead, turn_radius_m), across


@dataclass(frozen=True, slots=True)
class _Piece:
    line: int  # position of its swath line across the field
    t_m: float  # lateral position of the line
    lo_m: float  # along-pass extent
    hi_m: float
    lo_cut: bool = False  # the end is made by a cut zone (not the field's edge)
    hi_cut: bool = False


def field_passes(
    field: Polygon,
    pass_angle_rad: float,
    swath_m: float,
    zones: Sequence[Zone],
    turn_radius_m: float,
    *,
    spacing_m: float | None = None,
    edge_inset_m: float | None = None,
) -> list[Pass]:
    """The passes of ``field`` with its cut zones taken out, each end clear for its turn.

    Without cut zones these are exactly ``generate_passes`` (the paper's passes untouched);
    ``spacing_m`` and ``edge_inset_m`` as there.
    """
    cut = cut_zone_indices(zones, swath_m / 2.0)
    spacing = swath_m if spacing_m is None else spacing_m
    if not cut:
        return generate_passes(field, pass_angle_rad, swath_m, spacing_m=spacing, edge_inset_m=edge_inset_m)
    u, left = pass_axes(pass_angle_rad)
    n = (-left[0], -left[1])  # lines are numbered from the right-hand edge, as in generate_passes
    ahead, across = turn_reach(spacing / 2.0, turn_radius_m)  # turns span a spacing, not a swath
    reach = ahead + END_SLACK_M
    outlines = shapely.union_all([Polygon(zones[i].outline) for i in sorted(cut)])
    swept = shapely.union_all([along_sweep(Polygon(zones[i].outline), u, reach) for i in sorted(cut)])
    coords = np.asarray(field.exterior.coords)
    lateral, along = coords @ np.asarray(n), coords @ np.asarray(u)
    offsets = line_offsets(*inset_span(float(lateral.min()), float(lateral.max()), swath_m, spacing, edge_inset_m))
    s_lo, s_hi = float(along.min()) - 1.0, float(along.max()) + 1.0
    free = field.difference(swept)
    shapely.prepare(swept)
    pieces: list[_Piece] = []
    for k, t in enumerate(offsets):
        line = LineString([_xy(s_lo, t, u, n), _xy(s_hi, t, u, n)])
        for part in shapely.get_parts(free.intersection(line)):
            if isinstance(part, LineString) and part.length > _MIN_PIECE_M:
                s = np.asarray(part.coords) @ np.asarray(u)
                lo, hi = float(s.min()), float(s.max())
                cut_lo, cut_hi = (bool(shapely.dwithin(swept, shapely.Point(_xy(e, t, u, n)), 1e-6)) for e in (lo, hi))
                pieces.append(_Piece(k, t, lo, hi, cut_lo, cut_hi))
    rounds = [_circumscribed(z) for i, z in enumerate(zones) if i not in cut]
    others = shapely.union_all(rounds) if rounds else Polygon()
    pieces = _pull_back(pieces, outlines, others, u, n, reach, across, spacing)
    out: list[Pass] = []
    for p in sorted(pieces, key=lambda q: (q.line, q.lo_m)):
        if p.hi_m - p.lo_m > _MIN_PIECE_M:
            out.append(Pass(len(out), p.line, _xy(p.lo_m, p.t_m, u, n), _xy(p.hi_m, p.t_m, u, n)))
    return out


def _xy(s: float, t: float, u: tuple[float, float], n: tuple[float, float]) -> tuple[float, float]:
    return (s * u[0] + t * n[0], s * u[1] + t * n[1])


def _circumscribed(zone: Zone, quad_segs: int = 8) -> Polygon:
    """A polygon round ``zone`` (its outline, or a polygon circumscribing its circle)."""
    if zone.outline is not None:
        return Polygon(zone.outline)
    r = zone.radius_m / math.cos(math.pi / (4 * quad_segs))
    return shapely.Point(zone.center).buffer(r, quad_segs=quad_segs)


def _pull_back(
    pieces: list[_Piece],
    outlines: BaseGeometry,
    others: BaseGeometry,
    u: tuple[float, float],
    n: tuple[float, float],
    reach_m: float,
    across_m: float,
    jump_m: float,
) -> list[_Piece]:
    """Ends of neighbouring pieces of a cell shortened so the turn between them clears the outlines.

    Each end already lies ``reach_m`` before the outline straight ahead; where the outline is
    slanted or has a corner between the two lines, the band the turn sweeps (between the lines,
    widened by ``across_m``, beyond the nearer of the two ends) is looked up and both ends are
    pulled back to ``reach_m`` before its nearest point. At an end a cut zone makes, the other
    zones (``others``: trees beside the outline) count too, since no detour rounds them there.
    """
    lo = {id(p): p.lo_m for p in pieces}
    hi = {id(p): p.hi_m for p in pieces}
    both = outlines.union(others)
    for cell in cells_of(pieces, jump_m):
        for p, q in zip(cell, cell[1:]):
            t0, t1 = min(p.t_m, q.t_m) - across_m, max(p.t_m, q.t_m) + across_m
            big = 1e7
            # only what lies beyond the nearer end: beside the pieces the straight lines pass it
            geom = both if p.hi_cut or q.hi_cut else outlines
            ahead = _band(geom, u, n, t0, t1, min(p.hi_m, q.hi_m), big)
            if ahead is not None:
                e = ahead - reach_m
                hi[id(p)], hi[id(q)] = min(hi[id(p)], e), min(hi[id(q)], e)
            geom = both if p.lo_cut or q.lo_cut else outlines
            behind = _band(geom, u, n, t0, t1, -big, max(p.lo_m, q.lo_m), lowest=False)
            if behind is not None:
                e = behind + reach_m
                lo[id(p)], lo[id(q)] = max(lo[id(p)], e), max(lo[id(q)], e)
    return [_Piece(p.line, p.t_m, lo[id(p)], hi[id(p)], p.lo_cut, p.hi_cut) for p in pieces]


def _band(
    geom: BaseGeometry,
    u: tuple[float, float],
    n: tuple[float, float],
    t0: float,
    t1: float,
    s0: float,
    s1: float,
    lowest: bool = True,
) -> float | None:
    """The lowest (or highest) along-pass coordinate of ``geom`` in the band [s0, s1] x [t0, t1]."""
    band = Polygon([_xy(s0, t0, u, n), _xy(s1, t0, u, n), _xy(s1, t1, u, n), _xy(s0, t1, u, n)])
    inter = geom.intersection(band)
    if inter.is_empty:
        return None
    rings = [np.asarray(g.exterior.coords) for g in shapely.get_parts(inter) if isinstance(g, Polygon)]
    if not rings:
        return None  # only touches the band
    pts = np.concatenate(rings)
    s = pts @ np.asarray(u)
    return float(s.min() if lowest else s.max())


def _overlap(p: _Piece, q: _Piece) -> float:
    return min(p.hi_m, q.hi_m) - max(p.lo_m, q.lo_m)


def _continues(p: _Piece, q: _Piece, jump_m: float) -> bool:
    """Whether the turns between ``p`` and ``q`` can be flown as in a field: where a cut zone
    makes either end, the two ends must be within ``jump_m`` of each other along the pass (a
    concave corner of an outline is a new cell, not a turn back along its side)."""
    lo_ok = not (p.lo_cut or q.lo_cut) or abs(p.lo_m - q.lo_m) <= jump_m
    hi_ok = not (p.hi_cut or q.hi_cut) or abs(p.hi_m - q.hi_m) <= jump_m
    return lo_ok and hi_ok


def cells_of(pieces: Sequence[_Piece], jump_m: float = math.inf, span: int = 1) -> list[list[_Piece]]:
    """Boustrophedon cells: a piece continues the cell of the one piece it overlaps on the line
    before when that piece overlaps nothing else on its line, their cut ends are within
    ``jump_m`` (see ``_continues``) and it overlaps the cell's pieces on the ``span`` lines
    before (a skip-row order turns between lines that far apart); anything else starts a new cell."""
    by_line: dict[int, list[_Piece]] = {}
    for p in pieces:
        by_line.setdefault(p.line, []).append(p)
    cells: list[list[_Piece]] = []
    cell_of: dict[int, int] = {}
    prev: list[_Piece] = []
    prev_line = None
    for line in sorted(by_line):
        row = sorted(by_line[line], key=lambda q: q.lo_m)
        adjacent: list[_Piece] = prev if prev_line == line - 1 else []
        for q in row:
            touching = [p for p in adjacent if _overlap(p, q) > 0.0]
            if len(touching) == 1:
                p = touching[0]
                recent = cells[cell_of[id(p)]][-span:]
                if (
                    sum(1 for r in row if _overlap(p, r) > 0.0) == 1
                    and _continues(p, q, jump_m)
                    and all(_overlap(r, q) > 0.0 for r in recent)
                ):
                    cells[cell_of[id(p)]].append(q)
                    cell_of[id(q)] = cell_of[id(p)]
                    continue
            cell_of[id(q)] = len(cells)
            cells.append([q])
        prev, prev_line = row, line
    return cells


def ordered_passes(
    passes: list[Pass],
    strategy: str,
    spray_radius_m: float,
    turn_radius_m: float,
    zones: Sequence[Zone],
    clear: Callable[[list[Segment]], bool] | None = None,
    spacing_m: float | None = None,
) -> tuple[list[Pass], frozenset[int]]:
    """Directed passes in flight order, and the positions i after which the turn may slow down.

    Without cut zones: the strategy's order over the swath lines, the pieces of a line flown one
    after the other (as always). With cut zones: cell by cell, each cell in the strategy's order,
    the next cell the one whose entry is nearest (a way across a cut zone counts half its
    perimeter more, and entering or leaving a cell at a cut outline ``HOP_PENALTY_M``). With
    ``clear`` (a path is clear of every zone, inside the flight area), the few nearest entries are
    tried as a direct turn first, and one that is clear costs its length alone. ``spacing_m``:
    the distance between swath lines (default the swath; less with a swath overlap).
    """
    lines = lines_of(passes)
    cut = cut_zone_indices(zones, spray_radius_m)
    half = spray_radius_m if spacing_m is None else spacing_m / 2.0  # the turns' geometry: half a spacing
    if not cut:
        order = line_order(strategy, len(lines), half, turn_radius_m)
        flown = fly_lines(lines, list(order.order))
        line_pos = {line[0].line_index: k for k, line in enumerate(lines)}
        slows = {
            i
            for i, (a, b) in enumerate(zip(flown, flown[1:]))
            if order.order.index(line_pos[a.line_index]) in order.slow_turns and a.line_index != b.line_index
        }
        return flown, frozenset(slows)
    outlines = [Polygon(zones[i].outline) for i in sorted(cut)]
    near = 2.0 * (turn_reach(half, turn_radius_m)[0] + END_SLACK_M) + 2.0 * half
    span = skip_step(half, turn_radius_m) if strategy == "paper" else 1
    union = shapely.union_all(outlines)
    cells = _pass_cells(passes, union, near, 2.0 * half, span)

    def at_outline(xy: tuple[float, float]) -> bool:
        return bool(shapely.dwithin(union, shapely.Point(xy), near))

    out: list[Pass] = []
    slow: set[int] = set()
    todo = list(range(len(cells)))
    last: Pass | None = None
    while todo:
        if last is None:  # the first cell holds the first line's first piece, flown forward
            c = todo[0]
            flown, turns = _entries(cells[c], strategy, half, turn_radius_m)[0]
        else:
            options = []
            for c in todo:
                for flown, turns in _entries(cells[c], strategy, half, turn_radius_m):
                    cost = _hop_cost(last.end, flown[0].start, outlines)
                    # a way into a pass that starts, or out of one that ends (the way home too), a
                    # turn before an outline has to round it: prefer cells entered and left at the edge
                    cost += HOP_PENALTY_M * (at_outline(flown[0].start) + at_outline(flown[-1].end))
                    options.append((cost, c, flown, turns))
            options.sort(key=lambda o: o[0])
            if clear is not None:
                exit_pose = _pose(last, last.end)
                for k, (cost, c, flown, turns) in enumerate(options[:_TRIED_TURNS]):
                    path = dubins_shortest(exit_pose, _pose(flown[0], flown[0].start), turn_radius_m).segments()
                    if clear(path):
                        options[k] = (
                            path_length(path) + cost - _hop_cost(last.end, flown[0].start, outlines),
                            c,
                            flown,
                            turns,
                        )
                    else:
                        options[k] = (cost + HOP_PENALTY_M, c, flown, turns)
                options.sort(key=lambda o: o[0])
            _, c, flown, turns = options[0]
        slow |= {len(out) + j for j in turns}
        out += flown
        last = flown[-1]
        todo.remove(c)
    return out, frozenset(slow)


def _pose(p: Pass, xy: tuple[float, float]) -> tuple[float, float, float]:
    return (xy[0], xy[1], math.atan2(p.direction[1], p.direction[0]))


def _pass_cells(
    passes: Sequence[Pass], outlines: BaseGeometry, near_m: float, jump_m: float, span: int
) -> list[list[Pass]]:
    """``cells_of`` for passes (all oriented along the pass direction); an end within ``near_m``
    of a cut outline counts as made by it."""
    pieces = []
    back: dict[int, Pass] = {}
    shapely.prepare(outlines)
    for p in passes:
        ux, uy = p.direction
        s0, s1 = p.start[0] * ux + p.start[1] * uy, p.end[0] * ux + p.end[1] * uy
        c0, c1 = (bool(shapely.dwithin(outlines, shapely.Point(e), near_m)) for e in (p.start, p.end))
        piece = _Piece(p.line_index, 0.0, s0, s1, c0, c1)
        back[id(piece)] = p
        pieces.append(piece)
    return [[back[id(q)] for q in cell] for cell in cells_of(pieces, jump_m, span)]


def _entries(
    cell: list[Pass], strategy: str, spray_radius_m: float, turn_radius_m: float
) -> list[tuple[list[Pass], frozenset[int]]]:
    """The four ways to fly a cell (from its first or last line, first pass forward or back)."""
    order = line_order(strategy, len(cell), spray_radius_m, turn_radius_m)
    lines = [[p] for p in cell]
    out = []
    for mirrored in (False, True):
        seq = [len(cell) - 1 - k for k in order.order] if mirrored else list(order.order)
        for forward in (True, False):
            out.append((fly_lines(lines, seq, forward), order.slow_turns))
    return out


def _hop_cost(a: tuple[float, float], b: tuple[float, float], outlines: Sequence[Polygon]) -> float:
    hop = LineString([a, b]) if math.dist(a, b) > 0 else None
    cost = math.dist(a, b)
    if hop is not None:
        cost += sum(0.5 * o.length for o in outlines if o.intersects(hop))
    return cost
