"""True spray coverage: the swath footprint against the field (skip, overlap, outside).

The footprint of a spraying piece is the path buffered by r_p with flat ends (the boom is square
to the track). The target is the field less the obstacle zones (and holes). Overlap counts every
extra layer: sum of the pieces' areas on the target minus the area their union covers. (A single
arc tighter than r_p sweeps its inner side more than once; that self-overlap is not counted.)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from dataclasses import field as _field
from typing import TypeVar

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .background import in_two_threads
from .bands import swath_unions, union_of
from .obstacles import Zone, meets_another, zone_shapes
from .segments import Arc, Line, Segment, points_along

__all__ = [
    "PassCoverage",
    "Coverage",
    "footprint",
    "footprints",
    "SharedFootprints",
    "own_copy",
    "areas_within",
    "LocalClip",
    "target_area",
    "measure_coverage",
    "skip_area",
    "skip_and_unions",
    "PassUnions",
    "turned_meet",
    "boxes_meet",
    "pass_frame",
    "turned_bounds",
    "union_of",
]

_GROUP = 16  # polygons intersected with one local cut of a large geometry
_BOXES_AHEAD = 32  # boxes expected next, cut in one go
_CHUNK = 16  # passes whose coverage overlays run in one shapely call
_SHARES = 8  # and at most about this share of all the passes' overlay work
_LIGHT = 1000  # vertices a chunk may always hold (bare passes' rectangles: a chunk of _CHUNK)
_ON_LINE_M = 1e-9  # a straight piece this close to a pass's line runs along it
_ARC_STEP_RAD = 0.005  # arc boundaries of swaths: within r (1 - cos 0.0025), a few micrometres
_TOUCH_M = 1e-6  # boxes turned into the passes' frame this close may still touch (rounding of the turn)

R = TypeVar("R")  # what a caller makes of each chunk of passes


@dataclass(frozen=True, slots=True)
class PassCoverage:
    pass_index: int
    sprayed_m2: float  # footprint area on the target
    overlap_m2: float  # of it, on target already sprayed (earlier passes, in flight order)
    outside_m2: float  # footprint outside the field
    skip_m2: float  # the pass's nominal strip on the target that nothing sprayed


@dataclass(frozen=True, slots=True)
class Coverage:
    target_m2: float
    skip_area_m2: float
    overlap_area_m2: float
    outside_area_m2: float
    coverage_pct: float
    passes: tuple[PassCoverage, ...]
    # (skip, overlap) geometry, built only when a picture asks for it
    _pictures: Callable[[], tuple[BaseGeometry, BaseGeometry]] = _field(repr=False, compare=False)
    _built: list[tuple[BaseGeometry, BaseGeometry]] = _field(default_factory=list, repr=False, compare=False)

    def _geometry(self) -> tuple[BaseGeometry, BaseGeometry]:
        if not self._built:
            self._built.append(self._pictures())
        return self._built[0]

    @property
    def skip(self) -> BaseGeometry:
        """The unsprayed target (for pictures)."""
        return self._geometry()[0]

    @property
    def overlap(self) -> BaseGeometry:
        """The target sprayed more than once (for pictures)."""
        return self._geometry()[1]


class SharedFootprints:
    """Arc footprints built once and shared by the stages that build them again: section control
    (what each pass sprays), pass control's skip (section control's budget) and coverage.

    An arc's annular sector has thousands of vertices, built in bulk (``footprints``); a line's
    rectangle costs less than looking it up. Keyed by the arc's value and the radius: equal arcs
    have the same footprint, to the bit. The polygons are shared: whoever prepares one (an index
    GEOS builds lazily, not safe across threads) prepares a copy of its own (``own_copy``).
    """

    __slots__ = ("_arcs",)

    def __init__(self) -> None:
        self._arcs: dict[tuple[Arc, float], BaseGeometry] = {}

    def arcs(self, arcs: Sequence[Arc], spray_radius_m: float) -> list[BaseGeometry]:
        """The footprint of each of ``arcs`` (of at least the radius), those not built before built now."""
        keys = [(a, spray_radius_m) for a in arcs]
        new = [k for k in dict.fromkeys(keys) if k not in self._arcs]
        if new:
            self._arcs.update(zip(new, _annular_sectors([a for a, _ in new], spray_radius_m).tolist()))
        return [self._arcs[k] for k in keys]

    def keep_only(self, segments: Sequence[Segment]) -> None:
        """Forget every footprint but those of ``segments`` (the ones still to be asked for)."""
        wanted = set(segments)
        self._arcs = {k: v for k, v in self._arcs.items() if k[0] in wanted}


def own_copy(geom: BaseGeometry) -> BaseGeometry:
    """An equal geometry that is no other's (WKB keeps every coordinate to the bit)."""
    out: BaseGeometry = shapely.from_wkb(shapely.to_wkb(geom))
    return out


def footprints(
    segments: Sequence[Segment], spray_radius_m: float, shared: SharedFootprints | None = None
) -> np.ndarray:
    """``footprint`` of each of ``segments``, as an array; the lines' rectangles built in bulk,
    the arcs' too, or taken from ``shared``."""
    out = np.empty(len(segments), dtype=object)
    lines = [i for i, seg in enumerate(segments) if isinstance(seg, Line)]
    if lines:
        ends = np.array([(*segments[i].start, *segments[i].end) for i in lines], dtype=float)
        x0, y0, x1, y1 = ends.T
        h = np.arctan2(y1 - y0, x1 - x0)
        nx, ny = -np.sin(h) * spray_radius_m, np.cos(h) * spray_radius_m
        ring = np.stack(
            [
                np.column_stack(c)
                for c in ((x0 + nx, y0 + ny), (x1 + nx, y1 + ny), (x1 - nx, y1 - ny), (x0 - nx, y0 - ny))
            ],
            axis=1,
        )
        out[lines] = shapely.polygons(ring)
    wide = [i for i, seg in enumerate(segments) if isinstance(seg, Arc) and seg.radius_m >= spray_radius_m]
    if wide:
        arcs: list[Arc] = [segments[i] for i in wide]  # type: ignore[misc]
        built = _annular_sectors(arcs, spray_radius_m) if shared is None else shared.arcs(arcs, spray_radius_m)
        out[wide] = built
    for i, seg in enumerate(segments):
        if isinstance(seg, Arc) and seg.radius_m < spray_radius_m:
            out[i] = footprint(seg, spray_radius_m)
    return out


def _annular_sectors(arcs: Sequence[Arc], r: float) -> np.ndarray:
    """``footprint`` of arcs at least ``r`` in radius, built in bulk: the same vertices, to the bit
    (an arc of radius r: the sector, its inner ring the centre alone)."""
    sweep = np.array([a.sweep_rad for a in arcs])
    n = np.maximum(2, np.ceil(np.abs(sweep) / _ARC_STEP_RAD).astype(int) + 1)
    arc_i = np.repeat(np.arange(len(arcs)), n)
    i = np.arange(len(arc_i)) - np.repeat(np.cumsum(n) - n, n)
    # np.linspace(0, sweep, n): i * (sweep / (n - 1)), its last value sweep itself
    y = i * (sweep / (n - 1))[arc_i]
    y[np.cumsum(n) - 1] = sweep
    ang = np.array([a.start_angle_rad for a in arcs])[arc_i] + y
    cx, cy = np.array([a.center for a in arcs]).T
    radius = np.array([a.radius_m for a in arcs])
    cos, sin = np.cos(ang), np.sin(ang)
    outer = np.column_stack((cx[arc_i] + (radius + r)[arc_i] * cos, cy[arc_i] + (radius + r)[arc_i] * sin))
    inner = np.column_stack((cx[arc_i] + (radius - r)[arc_i] * cos, cy[arc_i] + (radius - r)[arc_i] * sin))
    # each ring: its outer points forward, then its inner points backward (or the centre)
    m = np.where(radius > r, n, 1)
    size = n + m
    ring_start = np.cumsum(size) - size
    start = np.cumsum(n) - n
    coords = np.empty((int(size.sum()), 2))
    coords[np.repeat(ring_start, n) + i] = outer
    annular = m[arc_i] > 1
    back = np.repeat(start + n - 1, n) - i  # the inner point taken at each position
    coords[(np.repeat(ring_start + n, n) + i)[annular]] = inner[back][annular]
    sector = np.flatnonzero(m == 1)
    coords[ring_start[sector] + n[sector]] = np.column_stack((cx[sector], cy[sector]))
    rings = shapely.linearrings(coords, indices=np.repeat(np.arange(len(arcs)), size))
    return np.asarray(shapely.polygons(rings))


class LocalClip:
    """A large geometry (a field less a thousand zones) cut to small boxes quickly.

    ``geom`` is split once into its shells and holes, the holes in an STRtree; the part of
    ``geom`` in a box is then the shells in the box less the few holes the tree finds there,
    instead of one overlay against every hole of the whole field per box.
    """

    def __init__(self, geom: BaseGeometry) -> None:
        parts = [p for p in shapely.get_parts(geom) if isinstance(p, Polygon) and not p.is_empty]
        self._shells = [Polygon(p.exterior) for p in parts]
        holes = [Polygon(r) for p in parts for r in p.interiors]
        self._holes = np.array(holes, dtype=object)
        self._tree = shapely.STRtree(self._holes) if holes else None
        self._shell_bounds = np.array([s.bounds for s in self._shells]).reshape(-1, 4)
        self._plain = geom if not holes and len(parts) == 1 else None
        self._last: tuple[tuple[float, float, float, float], BaseGeometry] | None = None
        self._ahead: list[tuple[float, float, float, float]] = []  # the boxes ``box`` will be asked for
        self._next = 0  # the next of them
        self._ready: dict[tuple[float, float, float, float], BaseGeometry] = {}

    @classmethod
    def pair(cls, a: BaseGeometry, b: BaseGeometry) -> tuple[LocalClip, LocalClip]:
        """Clips of ``a`` and ``b``: one shared when they are the same geometry (a field with
        nothing cut out of it is its own target), so that each box is cut once."""
        ca = cls(a)
        return ca, ca if b is a else cls(b)

    def expect(self, bounds: Sequence[tuple[float, float, float, float]]) -> None:
        """The boxes ``box`` will be asked for next, in order: cut ``_BOXES_AHEAD`` at a time by ``boxes``."""
        self._ahead, self._next, self._ready = list(bounds), 0, {}

    def box(self, xmin: float, ymin: float, xmax: float, ymax: float) -> BaseGeometry:
        """The part of the geometry inside the box (the same box asked again: the same cut; one
        thread's cache: the threads of ``in_two_threads`` cut by ``boxes``)."""
        key = (xmin, ymin, xmax, ymax)
        expected = self._next < len(self._ahead) and self._ahead[self._next] == key
        if self._last is not None and self._last[0] == key:
            self._next += expected  # (the same box expected twice in a row)
            return self._last[1]
        if expected:
            if key not in self._ready:
                soon = self._ahead[self._next : self._next + _BOXES_AHEAD]
                self._ready = dict(zip(soon, self.boxes(np.array(soon)).tolist()))
            self._next += 1
            self._last = (key, self._ready.pop(key))
        else:
            self._last = (key, self.boxes(np.array([key]))[0])
        return self._last[1]

    def boxes(self, bounds: np.ndarray) -> np.ndarray:
        """``box`` of each row of ``bounds`` (xmin, ymin, xmax, ymax), each step for all boxes in
        one shapely call: the shells in each box, less the holes the tree finds there."""
        bounds = np.asarray(bounds, dtype=float).reshape(-1, 4)
        boxes = shapely.box(*bounds.T)
        if self._plain is not None:
            return np.asarray(shapely.intersection(self._plain, boxes))
        b = self._shell_bounds
        meet = (
            (b[None, :, 0] <= bounds[:, None, 2])
            & (b[None, :, 2] >= bounds[:, None, 0])
            & (b[None, :, 1] <= bounds[:, None, 3])
            & (b[None, :, 3] >= bounds[:, None, 1])
        )
        box_i, shell_i = np.nonzero(meet)  # by box, then shell (in the order of the shells)
        pieces = shapely.intersection(np.array(self._shells, dtype=object)[shell_i], boxes[box_i])
        out = np.empty(len(bounds), dtype=object)
        cut = np.searchsorted(box_i, np.arange(len(bounds) + 1))
        for i, (lo, hi) in enumerate(zip(cut[:-1].tolist(), cut[1:].tolist())):
            out[i] = union_of(pieces[lo:hi])
        if self._tree is not None:
            src, hit = self._tree.query(boxes)
            by = np.argsort(src, kind="stable")  # each box's holes in the order a query of it alone gives
            src, hit = src[by], hit[by]
            # per box, its holes as one multipolygon (or None): the holes of valid polygons never
            # overlap, so no union is needed
            holes = np.empty(len(bounds), dtype=object)
            shapely.multipolygons(self._holes[hit], indices=src, out=holes)
            has = np.flatnonzero((np.bincount(src, minlength=len(bounds)) > 0) & ~shapely.is_empty(out))
            out[has] = shapely.difference(out[has], holes[has])
        return out


def footprint(seg: Segment, spray_radius_m: float) -> Polygon:
    """One piece's swath: the area the boom (2 r_p, square to the track) sweeps along it.

    Built exactly, so that the swaths of consecutive pieces meet along the boom without gaps: a
    rectangle for a line; for an arc the annular sector R +- r_p, or, for an arc tighter than
    r_p, the sector of radius R + r_p plus the opposite sector of radius r_p - R that the inner
    end of the boom sweeps beyond the centre.
    """
    r = spray_radius_m
    if isinstance(seg, Line):
        (x0, y0), (x1, y1) = seg.start, seg.end
        h = math.atan2(y1 - y0, x1 - x0)
        nx, ny = -math.sin(h) * r, math.cos(h) * r
        return Polygon([(x0 + nx, y0 + ny), (x1 + nx, y1 + ny), (x1 - nx, y1 - ny), (x0 - nx, y0 - ny)])
    n = max(2, math.ceil(abs(seg.sweep_rad) / _ARC_STEP_RAD) + 1)
    a = seg.start_angle_rad + np.linspace(0.0, seg.sweep_rad, n)
    cx, cy = seg.center

    def ring(rad: float, ang: np.ndarray) -> np.ndarray:
        return np.column_stack((cx + rad * np.cos(ang), cy + rad * np.sin(ang)))

    outer = ring(seg.radius_m + r, a)
    if seg.radius_m > r:
        return Polygon(np.vstack([outer, ring(seg.radius_m - r, a[::-1])]))
    sector = Polygon(np.vstack([outer, [(cx, cy)]]))
    if seg.radius_m == r:
        return sector
    beyond = Polygon(np.vstack([ring(r - seg.radius_m, a + math.pi), [(cx, cy)]]))
    return union_of([sector, beyond])


def target_area(field: Polygon, zones: Sequence[Zone], holes: Sequence[Polygon] = ()) -> BaseGeometry:
    """The field less the zones and holes: what should get pesticide. The shapes that meet no
    other are cut out as they are (a multipolygon of them is valid); only those that meet are
    unioned first (a union of a thousand trees was a quarter of a second)."""
    cut = np.array([*zone_shapes(zones), *holes], dtype=object)  # a polygon zone by its outline
    if not len(cut):
        return field
    meets = meets_another(cut)
    parts = list(cut[~meets])
    if meets.any():
        parts += list(shapely.get_parts(shapely.union_all(cut[meets])))
    return field.difference(shapely.multipolygons(parts))


def areas_within(polys: np.ndarray, geom: BaseGeometry, inner: np.ndarray | None = None) -> np.ndarray:
    """Area of each of ``polys`` inside ``geom``.

    Those wholly inside (``inner``, e.g. the polygons a millimetre narrower, wholly inside) skip
    the intersection; the others are intersected in groups of neighbours with ``geom`` cut to
    the group's box, since an overlay costs as much as both geometries have vertices.
    """
    shapely.prepare(geom)
    out: np.ndarray = np.asarray(shapely.area(polys), dtype=float)
    rest = np.flatnonzero(~shapely.contains(geom, polys if inner is None else inner))
    if not len(rest):
        return out
    box = shapely.bounds(polys[rest])
    for chunk in np.array_split(np.arange(len(rest)), math.ceil(len(rest) / _GROUP)):
        b = box[chunk]
        local = shapely.intersection(geom, shapely.box(*b[:, :2].min(axis=0), *b[:, 2:].max(axis=0)))
        out[rest[chunk]] = shapely.area(shapely.intersection(polys[rest[chunk]], local))
    return out


# per pass index: the pieces whose swaths it is the union of (in order), and that union
PassUnions = dict[int, tuple[tuple[Segment, ...], BaseGeometry]]

# (pass index, its swath, the target in its box, its swath on the target, the earlier swaths it
# meets or None, the area of the latter two in common)
_Step = tuple[int, BaseGeometry, BaseGeometry, BaseGeometry, BaseGeometry | None, float]


class _NewCover:
    """The spraying pieces pass by pass in flight order, and what each pass newly covers.

    What a pass newly covers is its swath on the target less the earlier swaths it meets (an
    STRtree finds them), so no step works on the whole field's union at once.
    """

    def __init__(
        self,
        target: BaseGeometry,
        pieces: Sequence[tuple[int, Segment]],
        spray_radius_m: float,
        shared: SharedFootprints | None = None,
    ) -> None:
        kept = [(k, seg) for k, seg in pieces if seg.length_m > 1e-9]
        self.segments = [seg for _, seg in kept]
        self.polys = footprints(self.segments, spray_radius_m, shared)
        self.by_pass: dict[int, list[int]] = {}
        for i, (k, _) in enumerate(kept):
            self.by_pass.setdefault(k, []).append(i)
        self.order = list(self.by_pass)
        self.mines, self.disjoint = swath_unions(
            [[self.segments[i] for i in self.by_pass[k]] for k in self.order],
            [self.polys[self.by_pass[k]] for k in self.order],
            spray_radius_m,
        )
        self.tree = shapely.STRtree(self.mines) if len(self.mines) else None
        frame = pass_frame(self.segments)
        self.turned = None if frame is None or not len(self.mines) else turned_bounds(self.mines, frame)
        self.target = LocalClip(target)

    def unions(self) -> PassUnions:
        """Each pass's swath union with the pieces it is of, where it is no piece's own footprint
        (a footprint may be shared with other stages: its user must copy it, ``own_copy``)."""
        out: PassUnions = {}
        for k, mine in zip(self.order, self.mines.tolist()):
            at = self.by_pass[k]
            if not any(mine is poly for poly in self.polys[at]):
                out[k] = (tuple(self.segments[i] for i in at), mine)
        return out

    def each(self) -> Iterator[_Step]:
        """Per pass: (pass index, its swath, the target in its box, its swath on the target, the
        union of the earlier swaths it meets or None, the area of the latter two in common)."""
        for chunk in self.chunks(lambda steps: steps):
            yield from chunk

    def chunks(self, then: Callable[[list[_Step]], R]) -> Iterator[R]:
        """``each``, ``_CHUNK`` passes at a time: each overlay runs for all of them in one shapely
        call (the passes do not depend on each other here) and gives what it gives pass by pass;
        the chunks keep only a few passes' pieces of geometry alive at once. ``then``: what to
        make of each chunk, done with it (in two threads, ``in_two_threads``)."""
        return in_two_threads(lambda span: then(self._chunk(*span)), self._spans())

    def _spans(self) -> list[tuple[int, int]]:
        """The chunks, (first pass, one past the last): ``_CHUNK`` passes, fewer where their
        overlays are heavy. A pass weighs the vertices of its swath and of the earlier ones its
        box meets (a detour's arcs, thousands, against a bare pass's 4); a chunk weighs at most
        1 / ``_SHARES`` of all (or ``_LIGHT``), so that a few passes round a tree among bare ones
        are not one chunk that the other thread waits for."""
        n = len(self.order)
        weight = shapely.get_num_coordinates(self.mines).astype(float)
        if self.tree is not None:
            src, hit = self.tree.query(self.mines)
            keep = hit < src
            if self.turned is not None:
                keep &= turned_meet(self.turned[hit], self.turned[src])
            weight += np.bincount(src[keep], weights=weight[hit[keep]], minlength=n)
        limit = max(_LIGHT, float(weight.sum()) / _SHARES)
        spans: list[tuple[int, int]] = []
        lo, held = 0, 0.0
        for i, w in enumerate(weight.tolist()):
            if i > lo and (i - lo == _CHUNK or held + w > limit):
                spans.append((lo, i))
                lo, held = i, 0.0
            held += w
        return spans + [(lo, n)] if n else spans

    def _chunk(self, lo: int, hi: int) -> list[_Step]:
        """The steps of the passes from the ``lo``-th to the ``hi``-th (one past the last)."""
        mines = self.mines
        here = mines[lo:hi]
        t_here = self.target.boxes(shapely.bounds(here))
        mine_t = shapely.intersection(here, t_here)
        # the earlier swaths whose boxes meet each one's, then the exact test on those alone
        earlier: list[list[int]] = [[] for _ in range(hi - lo)]
        if self.tree is not None:
            src, hit = self.tree.query(here)
            keep = hit < src + lo
            if self.turned is not None:  # boxes in the passes' own frame: a tilted pass's box meets many
                keep &= turned_meet(self.turned[hit], self.turned[src + lo])
            src, hit = src[keep], hit[keep]
            by = np.lexsort((hit, src))
            src, hit = src[by], hit[by]
            meets = shapely.intersects(mines[hit], here[src])
            for a, b in zip(src[meets].tolist(), hit[meets].tolist()):
                earlier[a].append(b)
        prior = [union_of(mines[e]) if e else None for e in earlier]
        met = [j for j, e in enumerate(earlier) if e]
        again = np.zeros(hi - lo)
        if met:
            priors = np.array([prior[j] for j in met], dtype=object)
            again[met] = shapely.area(shapely.intersection(mine_t[met], priors))
        return [(self.order[lo + j], here[j], t_here[j], mine_t[j], prior[j], float(again[j])) for j in range(hi - lo)]


def boxes_meet(a: np.ndarray, b: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
    """Whether the boxes (xmin, ymin, xmax, ymax) of the rows of ``a`` and ``b`` meet, within ``margin_m``."""
    m = margin_m
    out: np.ndarray = (
        (a[:, 0] <= b[:, 2] + m) & (b[:, 0] <= a[:, 2] + m) & (a[:, 1] <= b[:, 3] + m) & (b[:, 1] <= a[:, 3] + m)
    )
    return out


def turned_meet(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether the ``turned_bounds`` rows of ``a`` and ``b`` meet, to within the turn's rounding
    (geometries that touch exactly may seem a rounding error apart once turned)."""
    return boxes_meet(a, b, _TOUCH_M)


def pass_frame(segments: Sequence[Segment]) -> tuple[float, float] | None:
    """The unit vector of the longest straight piece of ``segments`` (the passes' direction), or
    None where that is the map's own axis (boxes in it are the plain ones) or there is none."""
    lines = [seg for seg in segments if isinstance(seg, Line)]
    if not lines:
        return None
    longest = max(lines, key=lambda seg: seg.length_m)
    if longest.length_m <= 0.0:
        return None
    (x0, y0), (x1, y1) = longest.start, longest.end
    ux, uy = (x1 - x0) / longest.length_m, (y1 - y0) / longest.length_m
    return None if min(abs(ux), abs(uy)) < 1e-9 else (ux, uy)


def turned_bounds(geoms: np.ndarray, frame: tuple[float, float]) -> np.ndarray:
    """Each geometry's box in the frame ``frame`` (along, across): geometries whose turned boxes
    are apart by more than rounding cannot meet, a test that leaves the exact one fewer pairs of
    tilted parallel passes (whose plain boxes overlap a dozen neighbours') to check."""
    ux, uy = frame
    xy, owner = shapely.get_coordinates(geoms, return_index=True)
    out = np.empty((len(geoms), 4))
    out[:, :2], out[:, 2:] = np.inf, -np.inf  # an empty geometry meets nothing
    if len(xy):
        along, across = xy @ np.array([ux, uy]), xy @ np.array([-uy, ux])
        has = np.flatnonzero(np.bincount(owner, minlength=len(geoms)))
        first = np.searchsorted(owner, has)
        out[has, 0], out[has, 1] = np.minimum.reduceat(along, first), np.minimum.reduceat(across, first)
        out[has, 2], out[has, 3] = np.maximum.reduceat(along, first), np.maximum.reduceat(across, first)
    return out


def skip_area(
    target: BaseGeometry,
    pieces: Sequence[tuple[int, Segment]],
    spray_radius_m: float,
    shared: SharedFootprints | None = None,
) -> float:
    """The ``skip_area_m2`` of ``measure_coverage`` alone (the same sums, nothing else)."""
    return skip_and_unions(target, pieces, spray_radius_m, shared)[0]


def skip_and_unions(
    target: BaseGeometry,
    pieces: Sequence[tuple[int, Segment]],
    spray_radius_m: float,
    shared: SharedFootprints | None = None,
) -> tuple[float, PassUnions]:
    """``skip_area``, and the swath unions it was summed from (``_NewCover.unions``): section
    control sprays most passes whole, and their unions are these, to the bit."""
    cover = _NewCover(target, pieces, spray_radius_m, shared)
    covered = 0.0
    for _, _, _, mine_t, _, again in cover.each():
        covered += mine_t.area - again
    return max(0.0, float(target.area) - covered), cover.unions()


def measure_coverage(
    field: Polygon,
    target: BaseGeometry,
    pieces: Sequence[tuple[int, Segment]],
    spray_radius_m: float,
    strips: dict[int, Line] | None = None,
    shared: SharedFootprints | None = None,
) -> Coverage:
    """Coverage of the spraying ``pieces`` ((pass index, segment), in flight order).

    ``strips``: each pass's pre-planned line (its nominal strip is the line buffered by r_p), to
    tell per pass what it left unsprayed. ``shared``: arc footprints other stages built.

    Every figure is an exact area of swath polygons, summed pass by pass in flight order (see
    ``_NewCover``).
    """
    cover = _NewCover(target, pieces, spray_radius_m, shared)
    polys, by_pass, mines = cover.polys, cover.by_pass, cover.mines
    disjoint = dict(zip(cover.order, cover.disjoint.tolist()))
    local_target = cover.target
    local_field = local_target if field is target else LocalClip(field)

    def areas(steps: list[_Step]) -> list[tuple[int, float, float, float, float, float]]:
        """Per pass of a chunk: its swath on the target, its layers there, the area it shares
        with the earlier swaths, and its spray outside the field (all, and not sprayed before)."""
        swaths = np.array([mine for _, mine, *_ in steps], dtype=object)
        f_here = (
            np.array([step[2] for step in steps], dtype=object)
            if local_field is local_target
            else local_field.boxes(shapely.bounds(swaths))
        )
        out_here = shapely.difference(swaths, f_here)
        out_area = shapely.area(out_here)
        met = [j for j, step in enumerate(steps) if step[4] is not None]
        out_again = np.zeros(len(steps))
        if met:
            priors = np.array([steps[j][4] for j in met], dtype=object)
            out_again[met] = shapely.area(shapely.intersection(out_here[met], priors))
        on_target = shapely.area(np.array([step[3] for step in steps], dtype=object))
        return [
            (
                k,
                float(on_target[j]),
                # footprints that overlap nowhere: their areas on the target add up to their union's
                float(on_target[j]) if disjoint[k] else float(areas_within(polys[by_pass[k]], t_here).sum()),
                again,
                float(out_area[j]),
                float(out_again[j]),
            )
            for j, (k, _, t_here, _, _, again) in enumerate(steps)
        ]

    layers = covered = outside_total = 0.0
    per_pass = []
    for chunk in cover.chunks(areas):  # sums in flight order
        for k, mine_t_area, area_layers, again, out, out_again in chunk:
            per_pass.append((k, mine_t_area, area_layers - mine_t_area + again, out))
            layers += area_layers
            covered += mine_t_area - again
            outside_total += out - out_again
    total = float(target.area)
    wanted = {k: strips[k] for k, *_ in per_pass if k in strips} if strips else {}
    own = {k: [cover.segments[i] for i in by_pass[k]] for k in wanted}
    skips = _strip_skips(wanted, own, local_target, polys, spray_radius_m)
    passes = [PassCoverage(k, sprayed, ov, out, skips.get(k, 0.0)) for k, sprayed, ov, out in per_pass]

    def pictures() -> tuple[BaseGeometry, BaseGeometry]:
        union = union_of(mines) if len(mines) else Polygon()
        return target.difference(union), _multi_covered(list(mines)).intersection(target)

    return Coverage(
        target_m2=total,
        skip_area_m2=max(0.0, total - covered),
        overlap_area_m2=layers - covered,
        outside_area_m2=outside_total,
        coverage_pct=100.0 * covered / total if total > 0 else 0.0,
        passes=tuple(passes),
        _pictures=pictures,
    )


def _strip_skips(
    strips: dict[int, Line],
    own: dict[int, list[Segment]],
    target: LocalClip,
    pieces: np.ndarray,
    spray_radius_m: float,
) -> dict[int, float]:
    """Per pass: the area of its strip (its nominal line ``strips`` buffered by r_p) on the target
    that none of the swath ``pieces`` covers.

    The pass's own straight pieces along its line cover the strip where they run (their swaths
    are the strip's own slabs), so only the stretches between them (detours, ends), often none,
    are cut out of the target; each part of those is cut by the pieces that meet it (an STRtree
    of the pieces): the k-th piece meeting each part taken off all the parts of ``_CHUNK``
    passes in one shapely call.
    """
    gaps: list[Line] = []
    gap_pass: list[int] = []
    for k, line in strips.items():
        for a, b in _uncovered(line, own.get(k, [])):
            ends = points_along([line], np.array([a, b]))
            gaps.append(Line(tuple(ends[0]), tuple(ends[1])))
            gap_pass.append(k)
    out = dict.fromkeys(strips, 0.0)
    if not gaps:
        return out
    tree = shapely.STRtree(pieces) if len(pieces) else None
    rects = footprints(gaps, spray_radius_m)

    def uncovered(lo: int) -> tuple[np.ndarray, np.ndarray]:
        """The gaps from the ``lo``-th: each part's gap and its area that no piece covers."""
        arr = rects[lo : lo + _CHUNK * 4]
        cut = shapely.intersection(arr, target.boxes(shapely.bounds(arr)))
        parts, owner = shapely.get_parts(cut, return_index=True)
        if tree is not None and len(parts):
            part, near = tree.query(parts, predicate="intersects")
            by = np.argsort(part, kind="stable")
            part, near = part[by], near[by]
            rank = np.arange(len(part)) - np.searchsorted(part, part)  # the k-th piece meeting its part
            for k in range(int(rank.max()) + 1 if len(rank) else 0):
                sel = rank == k
                parts[part[sel]] = shapely.difference(parts[part[sel]], pieces[near[sel]])
        return owner + lo, shapely.area(parts)

    for gap, area in in_two_threads(uncovered, range(0, len(rects), _CHUNK * 4)):  # summed in order
        for g, a in zip(gap.tolist(), area.tolist()):
            out[gap_pass[g]] += a
    return out


def _uncovered(line: Line, segs: Sequence[Segment]) -> list[tuple[float, float]]:
    """The stretches (distances along ``line``) that none of ``segs`` runs along the line over."""
    (x0, y0), length = line.start, line.length_m
    if length <= 0.0:
        return []
    ux, uy = (line.end[0] - x0) / length, (line.end[1] - y0) / length
    runs = []
    for seg in segs:
        if isinstance(seg, Line):
            (ax, ay), (bx, by) = seg.start, seg.end
            off = max(abs((ax - x0) * uy - (ay - y0) * ux), abs((bx - x0) * uy - (by - y0) * ux))
            if off < _ON_LINE_M:
                sa, sb = (ax - x0) * ux + (ay - y0) * uy, (bx - x0) * ux + (by - y0) * uy
                runs.append((max(0.0, min(sa, sb)), min(length, max(sa, sb))))
    out, at = [], 0.0
    for a, b in sorted(runs):
        if a > at + _ON_LINE_M:
            out.append((at, a))
        at = max(at, b)
    if length > at + _ON_LINE_M:
        out.append((at, length))
    return out


def _multi_covered(polys: list[BaseGeometry]) -> BaseGeometry:
    """Where at least two of ``polys`` overlap (for pictures; areas come from the layer count)."""
    if len(polys) < 2:
        return Polygon()
    tree = shapely.STRtree(polys)
    parts = []
    for i, p in enumerate(polys):
        for j in tree.query(p):
            if j > i:
                inter = p.intersection(polys[j])
                if not inter.is_empty:
                    parts.append(inter)
    return union_of(parts) if parts else Polygon()
