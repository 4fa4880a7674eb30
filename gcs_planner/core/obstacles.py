"""Obstacle zones, which passes they block, and the paper's small-obstacle model (Fig. 3b)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from .passes import Pass

__all__ = [
    "Zone",
    "Blockage",
    "find_blockages",
    "hugged_circle",
    "is_small",
    "zone_shape",
    "zone_shapes",
    "meets_another",
    "grown_outline",
]

# A grown outline's corners are mitred (never closer than the distance, few vertices), but a
# corner sharper than this is bevelled rather than sent out as a long spike.
_MITRE_LIMIT = 3.0


@dataclass(frozen=True, slots=True)
class Zone:
    """An obstacle zone: radius = obstacle radius r_d + safety distance r_1 (metres).

    ``outline`` is set for a polygon obstacle or hole: the keep-out polygon (local metres, already
    grown by the same distances as the radius). ``center`` and ``radius_m`` are then its enclosing
    circle, a conservative bound for code that only handles circles.
    """

    name: str
    center: tuple[float, float]
    radius_m: float
    outline: tuple[tuple[float, float], ...] | None = None
    hole: bool = False  # a hole of the field (fenced by its own polygon, not as a zone)

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise ValueError(f"zone {self.name!r}: radius_m must be > 0, got {self.radius_m!r}")
        if self.outline is not None and len(self.outline) < 3:
            raise ValueError(f"zone {self.name!r}: outline needs >= 3 vertices, got {len(self.outline)}")


def zone_shape(zone: Zone, quad_segs: int = 32) -> Polygon:
    """The area ``zone`` keeps clear: its outline, or its circle (a polygon ``quad_segs`` per quarter)."""
    shape: Polygon = zone_shapes((zone,), quad_segs)[0]
    return shape


def zone_shapes(zones: Sequence[Zone], quad_segs: int = 32) -> np.ndarray:
    """``zone_shape`` of each of ``zones``, as an array: the circles in one buffer call (the same
    polygons as ``Point.buffer``'s)."""
    out = np.array([None if z.outline is None else Polygon(z.outline) for z in zones], dtype=object)
    circles = [k for k, z in enumerate(zones) if z.outline is None]
    if circles:
        centres = shapely.points([zones[k].center for k in circles])
        out[circles] = shapely.buffer(centres, [zones[k].radius_m for k in circles], quad_segs=quad_segs)
    return out


def meets_another(polys: np.ndarray) -> np.ndarray:
    """Whether each of ``polys`` meets (touches or overlaps) any other of them: one tree query for
    all. Those that meet none are apart from all the others, so they need no union (a thousand
    trees, at least a few metres apart, are simply many polygons)."""
    a, b = shapely.STRtree(polys).query(polys, predicate="intersects")
    out = np.zeros(len(polys), dtype=bool)
    out[a[a != b]] = True
    return out


def grown_outline(polygon: Polygon, grow_m: float) -> tuple[tuple[float, float], ...]:
    """``polygon`` grown by ``grow_m`` metres (mitred corners, so every point of the round offset
    is inside), as the vertex ring of a keep-out outline."""
    grown = polygon.buffer(grow_m, join_style="mitre", mitre_limit=_MITRE_LIMIT) if grow_m > 0 else polygon
    if not isinstance(grown, Polygon):  # a polygon grown is one polygon; keep the biggest part if not
        grown = max(shapely.get_parts(grown), key=lambda g: g.area)
    ring = Polygon(grown.exterior)  # a keep-out has no holes: an enclosed courtyard is kept out too
    return tuple((float(x), float(y)) for x, y in list(ring.exterior.coords)[:-1])


@dataclass(frozen=True, slots=True)
class Blockage:
    """A zone that intersects a pass, in that pass's frame (s along travel, t to the left)."""

    zone_index: int
    pass_index: int
    s_m: float
    t_m: float  # signed lateral offset of the zone centre; |t_m| is the paper's l
    radius_m: float

    @property
    def l_m(self) -> float:
        return abs(self.t_m)


def find_blockages(passes: list[Pass], zones: list[Zone]) -> list[Blockage]:
    """Every (zone, pass) pair where the zone intersects the pass (distance to the pass < r).

    The paper's "avoided" test (Step 2). Vectorised over zones, so a thousand zones over hundreds
    of passes stays cheap.
    """
    if not zones or not passes:
        return []
    centers = np.array([z.center for z in zones], dtype=float)
    radii = np.array([z.radius_m for z in zones], dtype=float)
    found: list[Blockage] = []
    for p in passes:
        st = p.to_local(centers)
        s, t = st[:, 0], st[:, 1]
        ds = np.maximum(0.0, np.maximum(-s, s - p.length_m))
        hit = np.flatnonzero(np.hypot(ds, t) < radii)
        for i in hit[np.argsort(s[hit], kind="stable")]:
            found.append(Blockage(int(i), p.index, float(s[i]), float(t[i]), float(radii[i])))
    return found


def hugged_circle(t_m: float, radius_m: float, side: int, turn_radius_m: float) -> tuple[float, float]:
    """The circle a detour to ``side`` (+1 left, -1 right) hugs: (lateral centre, radius).

    A zone tighter than the turn radius (r < r_z) cannot be followed; it is replaced by the
    radius-r_z circle on the perpendicular through its centre, internally tangent to the zone at
    its extreme point on ``side`` (the paper's O_i1 / O_i2). Otherwise the zone itself.
    """
    if side not in (1, -1):
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    if not is_small(radius_m, turn_radius_m):
        return t_m, radius_m
    extreme = t_m + side * radius_m
    return extreme - side * turn_radius_m, turn_radius_m


def is_small(radius_m: float, turn_radius_m: float) -> bool:
    """The paper's small obstacle: zone radius below the minimum turn radius."""
    return radius_m < turn_radius_m and not math.isclose(radius_m, turn_radius_m)
