"""Exclusion circles for the fence: merging the pair with the smallest covering circle that stays off the route."""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString

__all__ = ["FenceCircle", "RouteReach", "merge_circles"]

_REACH_MARGIN_M = 1e-6  # beyond rounding: a circle this much wider than the reach holds the route
_ALL_PAIRS = 50_000  # pairs of circles that are all looked at (fewer than the reach's grid costs)


@dataclass(frozen=True, slots=True)
class FenceCircle:
    """An exclusion circle (local metres) and the zones it stands for."""

    center: tuple[float, float]
    radius_m: float
    zones: tuple[str, ...]


class _VertexGrid:
    """Counts of the route's vertices on a grid, with prefix sums: whether a circle surely holds one.

    A vertex in a cell wholly inside the square inscribed in a circle lies within the circle, so
    the route comes that close; the exact distance is needed only for circles where no such cell
    holds a vertex (near a route that passes every few metres, few do).
    """

    def __init__(self, xy: np.ndarray, max_cells: int = 1_000_000, every: int = 4) -> None:
        # every few vertices are enough (the route is sampled every few centimetres): any vertex
        # counted is one of the route's, so a circle found to hold one surely does
        xy = xy[::every]
        self.lo = xy.min(axis=0)
        span = np.maximum(xy.max(axis=0) - self.lo, 1e-9)
        self.cell = max(0.25, float(math.sqrt(span[0] * span[1] / max_cells)), float(max(span) / 10_000))
        self.shape = (np.floor(span / self.cell).astype(int) + 1)[::-1]  # rows (y), columns (x)
        cells = np.floor((xy - self.lo) / self.cell).astype(np.int64)
        counts = np.bincount(cells[:, 1] * self.shape[1] + cells[:, 0], minlength=int(self.shape[0] * self.shape[1]))
        self.sums = np.zeros((self.shape[0] + 1, self.shape[1] + 1), dtype=np.int32)
        self.sums[1:, 1:] = counts.reshape(self.shape).cumsum(axis=0, dtype=np.int32).cumsum(axis=1, dtype=np.int32)

    def holds_vertex(self, centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """True where a route vertex lies surely within ``radius`` of ``centre`` (rows)."""
        half = 0.999 * radius / math.sqrt(2.0)  # the inscribed square, a little smaller
        rel = (centre - self.lo) / self.cell
        h = (half / self.cell)[:, None]
        first = np.clip(np.ceil(rel - h), 0, self.shape[::-1]).astype(int)  # first whole cell (x, y)
        stop = np.clip(np.floor(rel + h), 0, self.shape[::-1]).astype(int)  # one past the last
        stop = np.maximum(stop, first)
        s = self.sums
        n: np.ndarray = (
            s[stop[:, 1], stop[:, 0]]
            - s[first[:, 1], stop[:, 0]]
            - s[stop[:, 1], first[:, 0]]
            + s[first[:, 1], first[:, 0]]
        )
        held: np.ndarray = n > 0
        return held


class RouteReach:
    """Upper bounds of the distance to the polyline ``route_xy`` from the points of a box.

    The distance is taken at a grid of points ``g`` apart over the box (at most about
    ``max_points``, one nearest-segment query each); at any point of the box it is at most the
    distance at the nearest grid point plus the way to it, since a distance changes no faster
    than the point moves.
    """

    def __init__(self, route_xy: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_points: int = 4096) -> None:
        span = np.maximum(hi - lo, 0.0)
        self.g = max(1e-3, math.sqrt(max(float(span[0] * span[1]), 1e-12) / max_points), float(max(span)) / max_points)
        self.lo = lo
        self.shape = (np.ceil(span / self.g).astype(int) + 1)[::-1]  # rows (y), columns (x)
        ys, xs = (lo[1] + self.g * np.arange(self.shape[0]), lo[0] + self.g * np.arange(self.shape[1]))
        gx, gy = np.meshgrid(xs, ys)
        segments = shapely.linestrings(np.stack([route_xy[:-1], route_xy[1:]], axis=1))
        _, dist = shapely.STRtree(segments).query_nearest(
            shapely.points(gx.ravel(), gy.ravel()), return_distance=True, all_matches=False
        )
        self.dist = dist.reshape(self.shape)

    @property
    def most(self) -> float:
        """A bound for every point of the box."""
        return float(self.dist.max()) + self.g / math.sqrt(2.0)

    def at(self, xy: np.ndarray) -> np.ndarray:
        """A bound for each of the points ``xy`` (rows) of the box."""
        cell = np.clip(np.rint((xy - self.lo) / self.g).astype(int), 0, self.shape[::-1] - 1)
        node = self.lo + self.g * cell
        out: np.ndarray = self.dist[cell[:, 1], cell[:, 0]] + np.hypot(*(xy - node).T)
        return out


def _covering_radii(
    xy_a: np.ndarray, r_a: np.ndarray, xy_b: np.ndarray, r_b: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """The distances between circles a and b (rows) and the radii of their covering circles, as
    ``_cover`` finds them to the last bit."""
    d = np.hypot(xy_b[..., 0] - xy_a[..., 0], xy_b[..., 1] - xy_a[..., 1])
    cover = np.maximum(np.maximum(r_a, r_b), (d + r_a + r_b) / 2.0)
    return d, cover


def _covering_centres(
    xy_a: np.ndarray, r_a: np.ndarray, xy_b: np.ndarray, r_b: np.ndarray, d: np.ndarray, cover: np.ndarray
) -> np.ndarray:
    """The centres of the covering circles of ``_covering_radii``, as ``_cover`` places them: on
    the line between the two, or at either if it holds the other."""
    t = ((cover - r_a) / np.where(d > 0, d, 1.0))[:, None]
    inner: np.ndarray = np.where(
        (d + r_b <= r_a)[:, None], xy_a, np.where((d + r_a <= r_b)[:, None], xy_b, xy_a + t * (xy_b - xy_a))
    )
    return inner


def _candidate_pairs(xy: np.ndarray, r: np.ndarray, route_xy: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i < j) of circles whose covering circle may stay clear of the route: those
    whose covering radius is within the route's reach from its centre (``RouteReach``); the
    route comes closer than the radius to the centre of any other. Found by a tree query of the
    centres, not among all n (n - 1) / 2 pairs: where the route sweeps the field every few metres,
    a circle has a handful of candidates (without a route, or with up to ``_ALL_PAIRS`` pairs,
    every pair is one)."""
    n = len(xy)
    if route_xy is None or len(route_xy) < 2 or n * (n - 1) // 2 <= _ALL_PAIRS:
        i, j = np.triu_indices(n, 1)
        return i, j
    reach = RouteReach(route_xy, xy.min(axis=0), xy.max(axis=0))
    # a covering radius (d + r_i + r_j) / 2 within reach puts the centres within twice the reach
    far = 2.0 * (reach.most + _REACH_MARGIN_M)
    a, b = shapely.STRtree(shapely.points(xy)).query(shapely.points(xy), predicate="dwithin", distance=far)
    keep = a < b
    a, b = a[keep], b[keep]
    d, cover = _covering_radii(xy[a], r[a], xy[b], r[b])
    centre = _covering_centres(xy[a], r[a], xy[b], r[b], d, cover)
    near = cover <= reach.at(centre) + _REACH_MARGIN_M
    return a[near], b[near]


def merge_circles(circles: list[FenceCircle], route_xy: np.ndarray, budget: int) -> list[FenceCircle]:
    """Merge the pair with the smallest covering circle that stays clear of the route, until at
    most ``budget`` circles are left or no pair can merge.

    Pairs are taken in the order a scan of all pairs would pick them (covering radius, then
    position of the first, of the second): the original pairs sorted once and checked against
    the route in vectorised batches, the pairs of merged circles beside them (``_MergedPairs``).
    """
    if len(circles) <= budget:
        return circles
    route = LineString(route_xy) if len(route_xy) > 1 else None
    if route is not None:
        shapely.prepare(route)
    grid = _VertexGrid(route_xy) if route is not None else None
    alive: dict[int, FenceCircle] = dict(enumerate(circles))  # rank (list position order) -> circle
    xy = np.array([c.center for c in circles])
    r = np.array([c.radius_m for c in circles])
    i, j = _candidate_pairs(xy, r, route_xy if route is not None else None)
    d, cover = _covering_radii(xy[i], r[i], xy[j], r[j])
    order = np.lexsort((j, i, cover))
    cover, i, j, dist = cover[order], i[order], j[order], d[order]
    n_pairs = len(i)
    il, jl, cl = i.tolist(), j.tolist(), cover.tolist()  # the scan below reads them one by one
    # the first clear pair at or after each sorted pair checked so far (the check runs in batches)
    next_clear: list[int] = []
    head = 0
    later = _MergedPairs(circles)
    rank = len(circles)

    def clear(c: FenceCircle) -> bool:
        if route is None or grid is None:
            return True
        return bool(_clear_of(route, grid, np.array([c.center]), np.array([c.radius_m]))[0])

    def clear_batch(lo: int, hi: int) -> np.ndarray:
        if route is None or grid is None:
            return np.ones(hi - lo, dtype=bool)
        a, b, big = i[lo:hi], j[lo:hi], cover[lo:hi]
        return _clear_of(route, grid, _covering_centres(xy[a], r[a], xy[b], r[b], dist[lo:hi], big), big)

    def first_clear(k: int) -> int:
        """The first sorted pair from ``k`` on that is clear of the route and still alive (or n_pairs)."""
        while k < n_pairs:
            if k >= len(next_clear):
                lo, hi = len(next_clear), min(n_pairs, k + 4096)
                at = np.where(clear_batch(lo, hi), np.arange(lo, hi), hi)
                next_clear.extend(np.minimum.accumulate(at[::-1])[::-1].tolist())
            k = next_clear[k]  # runs of pairs that are not clear skipped at once
            if k < len(next_clear):
                if il[k] in alive and jl[k] in alive:
                    return k
                k += 1
        return n_pairs

    while len(alive) > budget:
        head = first_clear(head)
        from_sorted = (cl[head], il[head], jl[head]) if head < n_pairs else None
        top = later.top(alive)
        if from_sorted is None and top is None:
            break
        if top is not None and (from_sorted is None or top < from_sorted):
            _, a, b = top
            merged = _cover(alive[a], alive[b])
            if not clear(merged):
                later.skip(alive)
                continue
        else:
            _, a, b = from_sorted  # type: ignore[misc]
            head += 1
            merged = _cover(alive[a], alive[b])
        del alive[a], alive[b]
        alive[rank] = merged
        later.merge(a, b, rank, merged, alive)
        rank += 1
    return list(alive.values())


def _clear_of(route: LineString, grid: _VertexGrid, centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Whether the (prepared) route stays at least ``radius`` from each ``centre`` (rows).

    Distance tests against the prepared route (its segments indexed), the exact distance only
    within a nanometre either side of the radius: a route of 250,000 vertices costs a full scan per exact
    distance, which the circles of a cluster the route keeps away from would pay each.
    """
    out = ~grid.holds_vertex(centre, radius)  # a vertex well inside: surely not clear
    left = np.flatnonzero(out)
    pts = shapely.points(centre[left])
    out[left] = ~shapely.dwithin(route, pts, radius[left] - 1e-9)  # surely not clear where the route is this close
    maybe = left[out[left]]
    # beyond radius + 1 nm: clear (dwithin and distance may differ in their last bit)
    edge = maybe[shapely.dwithin(route, shapely.points(centre[maybe]), radius[maybe] + 1e-9)]
    out[edge] = shapely.distance(route, shapely.points(centre[edge])) >= radius[edge]  # on the edge: exact
    return out


class _MergedPairs:
    """The pairs of each merged circle with the circles alive when it was made, taken in the
    order (covering radius, other's rank, merged's rank): each merged circle's pairs sorted in
    one array, and a heap of each array's next pair, so a merge costs one vectorised pass over
    the circles, not a heap push per circle.
    """

    def __init__(self, circles: list[FenceCircle]) -> None:
        n = len(circles)
        self.xy = np.zeros((2 * n, 2))  # by rank: the n circles, then at most n - 1 merged ones
        self.r = np.zeros(2 * n)
        self.live = np.zeros(2 * n, dtype=bool)
        self.xy[:n], self.r[:n], self.live[:n] = [c.center for c in circles], [c.radius_m for c in circles], True
        self.pairs: dict[int, tuple[list[float], list[int]]] = {}  # merged rank -> its sorted pairs
        self.heap: list[tuple[float, int, int, int]] = []  # (cover, other, merged, position)

    def merge(self, a: int, b: int, m: int, c: FenceCircle, alive: dict[int, FenceCircle]) -> None:
        """Circles ``a`` and ``b`` became ``c``, of rank ``m``: its pairs with the others join."""
        self.live[a] = self.live[b] = False
        others = np.flatnonzero(self.live[:m])
        self.xy[m], self.r[m], self.live[m] = c.center, c.radius_m, True
        if len(others) == 0:
            return
        _, cover = _covering_radii(self.xy[others], self.r[others], self.xy[m], self.r[m])
        order = np.lexsort((others, cover))
        self.pairs[m] = (cover[order].tolist(), others[order].tolist())
        self._push(m, 0, alive)

    def _push(self, m: int, pos: int, alive: dict[int, FenceCircle]) -> None:
        cover, others = self.pairs[m]
        while pos < len(others) and others[pos] not in alive:
            pos += 1
        if pos < len(others):
            heapq.heappush(self.heap, (cover[pos], others[pos], m, pos))
        else:
            del self.pairs[m]

    def top(self, alive: dict[int, FenceCircle]) -> tuple[float, int, int] | None:
        """The first pair of two circles still alive, or None."""
        while self.heap:
            cover, k, m, pos = self.heap[0]
            if m in alive and k in alive:
                return cover, k, m
            heapq.heappop(self.heap)
            if m in alive:
                self._push(m, pos + 1, alive)
            else:
                self.pairs.pop(m, None)
        return None

    def skip(self, alive: dict[int, FenceCircle]) -> None:
        """Pass over the first pair (its covering circle meets the route)."""
        _, _, m, pos = heapq.heappop(self.heap)
        self._push(m, pos + 1, alive)


def _cover(a: FenceCircle, b: FenceCircle) -> FenceCircle:
    """The smallest circle containing both.

    Its radius is found as the pairs' radii are sorted by (``np.hypot``, the same sums), so that
    the order of the pairs is the order of the circles they make, to the last bit.
    """
    d = float(np.hypot(b.center[0] - a.center[0], b.center[1] - a.center[1]))
    r = max(max(a.radius_m, b.radius_m), (d + a.radius_m + b.radius_m) / 2.0)
    if d + b.radius_m <= a.radius_m:
        return FenceCircle(a.center, r, a.zones + b.zones)
    if d + a.radius_m <= b.radius_m:
        return FenceCircle(b.center, r, a.zones + b.zones)
    t = (r - a.radius_m) / d
    c = (a.center[0] + t * (b.center[0] - a.center[0]), a.center[1] + t * (b.center[1] - a.center[1]))
    return FenceCircle(c, r, a.zones + b.zones)
