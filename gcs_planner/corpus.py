"""Seeded random mission files of every kind a farm has, for the safety corpus (tests and bench).

Fields: rectangles, skewed quadrilaterals, L- and U-shapes, with and without a hole; any pass
angle; obstacles isolated, in clusters, or as tree rows along or across the passes. Every file is
a complete mission (origin, vehicle, obstacles) as a user would write it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Point, Polygon

from .geo import LocalFrame

__all__ = ["RandomField", "random_field", "random_polygon_field", "KINDS", "SHAPES"]

KINDS = ("rectangle", "skewed", "l_shape", "u_shape", "holed")
SHAPES = ("building", "l_building", "ditch", "hedge", "pond", "pond_hole", "yard_hole")  # polygon obstacles and holes
PASS_ANGLES_DEG = (0.0, 30.0, 45.0, 90.0, 117.0, 150.0)


@dataclass(frozen=True, slots=True)
class RandomField:
    """One random mission: its description (for the table) and its mission-file text."""

    seed: int
    kind: str
    layout: str  # isolated | clusters | tree_row
    obstacles: int
    toml: str
    side_files: dict[str, str]  # file name -> text, beside the mission file (the GeoJSON of a holed field)


def _outline(rng: np.random.Generator, kind: str) -> tuple[list[tuple[float, float]], list[list[tuple[float, float]]]]:
    w, h = float(rng.uniform(30, 140)), float(rng.uniform(30, 140))
    holes: list[list[tuple[float, float]]] = []
    if kind == "skewed":
        j = [float(v) for v in rng.uniform(-0.2, 0.2, 5)]
        pts = [(0.0, 0.0), (w, h * j[0]), (w * (1 + j[1]), h), (w * j[2], h * (1 + j[3]))]
    elif kind == "l_shape":
        bw, bh = w * float(rng.uniform(0.3, 0.6)), h * float(rng.uniform(0.3, 0.6))
        pts = [(0.0, 0.0), (w, 0.0), (w, h - bh), (w - bw, h - bh), (w - bw, h), (0.0, h)]
    elif kind == "u_shape":
        bw, bh = w * float(rng.uniform(0.25, 0.45)), h * float(rng.uniform(0.3, 0.6))
        x0 = (w - bw) / 2.0
        pts = [(0.0, 0.0), (w, 0.0), (w, h), (x0 + bw, h), (x0 + bw, h - bh), (x0, h - bh), (x0, h), (0.0, h)]
    else:
        pts = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    if kind == "holed":
        cx, cy = w * float(rng.uniform(0.35, 0.65)), h * float(rng.uniform(0.35, 0.65))
        hw, hh = float(rng.uniform(2, 6)), float(rng.uniform(2, 6))
        holes.append([(cx - hw, cy - hh), (cx + hw, cy - hh), (cx + hw, cy + hh), (cx - hw, cy + hh)])
    return pts, holes


def _obstacle_centres(
    rng: np.random.Generator, field: Polygon, layout: str, count: int, angle_rad: float
) -> list[tuple[float, float]]:
    x0, y0, x1, y1 = field.bounds
    inner = field.buffer(-1.0)
    out: list[tuple[float, float]] = []

    def inside_point() -> tuple[float, float]:
        for _ in range(200):
            p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
            if inner.contains(Point(p)):
                return p
        return (float(field.representative_point().x), float(field.representative_point().y))

    if layout == "tree_row":
        # a row of trees 3-6 m apart, along the passes or at a random angle across them
        along = angle_rad if rng.random() < 0.6 else float(rng.uniform(0, math.pi))
        step = float(rng.uniform(3.0, 6.0))
        start = inside_point()
        k = 0
        while len(out) < count and k < 4 * count:
            d = (k - count / 2.0) * step
            p = (start[0] + d * math.cos(along), start[1] + d * math.sin(along))
            k += 1
            if inner.contains(Point(p)):
                out.append(p)
        return out
    if layout == "clusters":
        seeds = [inside_point() for _ in range(max(1, count // 5))]
        while len(out) < count:
            c = seeds[int(rng.integers(len(seeds)))]
            p = (c[0] + float(rng.normal(0, 4.0)), c[1] + float(rng.normal(0, 4.0)))
            if inner.contains(Point(p)):
                out.append(p)
        return out
    return [inside_point() for _ in range(count)]


def random_field(seed: int, kind: str | None = None, layout: str | None = None) -> RandomField:
    """The random mission numbered ``seed`` (same seed, same file)."""
    rng = np.random.default_rng(seed)
    kind = kind or KINDS[int(rng.integers(len(KINDS)))]
    layout = layout or ("isolated", "clusters", "tree_row")[int(rng.integers(3))]
    pts, holes = _outline(rng, kind)
    field = Polygon(pts, holes)
    angle = PASS_ANGLES_DEG[int(rng.integers(len(PASS_ANGLES_DEG)))]
    rp, rz = float(rng.uniform(1.5, 3.5)), float(rng.uniform(1.0, 4.0))
    safety = float(rng.choice([0.0, 0.25, 0.5, 1.0]))
    speed = float(rng.uniform(3.0, 6.0))
    count = int(rng.integers(13, 26)) if layout == "tree_row" else int(rng.integers(2, 26))
    centres = _obstacle_centres(rng, field, layout, count, math.radians(angle))
    obstacles: list[str] = []
    for i, c in enumerate(centres):
        r = float(rng.uniform(0.3, 3.0))
        obstacles += ["[[obstacles]]", f'name = "o{i + 1}"', f"center = [{c[0]:.4f}, {c[1]:.4f}]", f"radius = {r:.3f}"]
    toml, side = _mission_text(pts, holes, angle, rp, speed, rz, safety, obstacles)
    return RandomField(seed, kind, layout, len(centres), toml, side)


def _mission_text(
    pts: list[tuple[float, float]],
    holes: list[list[tuple[float, float]]],
    angle: float,
    rp: float,
    speed: float,
    rz: float,
    safety: float,
    obstacles: list[str],
) -> tuple[str, dict[str, str]]:
    """The mission file of a random field (and its GeoJSON when it has holes)."""
    side: dict[str, str] = {}
    lines = ["schema = 1", "[mission]", f"origin = {{ lat = {_ORIGIN[0]}, lon = {_ORIGIN[1]}, alt = {_ORIGIN[2]} }}"]
    if holes:
        side["field.geojson"] = _geojson(pts, holes)
        lines += ["[field]", 'geojson = "field.geojson"']
    else:
        lines += ["[field]", "polygon = " + _coords(pts)]
    lines += [
        f"pass_angle_deg = {angle}",
        "[vehicle]",
        f"spray_radius = {rp:.3f}",
        f"speed = {speed:.3f}",
        f"min_turn_radius = {rz:.3f}",
        f"safety_distance = {safety}",
        "altitude = 3.0",
        *obstacles,
    ]
    return "\n".join(lines) + "\n", side


_ORIGIN = (48.1, 11.5, 500.0)


def random_polygon_field(seed: int) -> RandomField:
    """The random mission numbered ``seed`` with polygon obstacles and holes (same seed, same file).

    A rectangle, skewed or L-shaped field of 60-160 m with 1-3 of: a rectangular building, an
    L-shaped building, a ditch or a hedge (a line with a width, straight or bent, across or along
    the passes), a pond (an irregular polygon) or a pond / yard as a hole of the field; plus 0-6
    round trees. Any pass angle, r_p 1.5-3.5 m, r_z 1-4 m.
    """
    rng = np.random.default_rng(10_000_019 + seed)
    kind = ("rectangle", "skewed", "l_shape")[int(rng.integers(3))]
    w, h = float(rng.uniform(60, 160)), float(rng.uniform(60, 160))
    if kind == "skewed":
        j = [float(v) for v in rng.uniform(-0.15, 0.15, 4)]
        pts = [(0.0, 0.0), (w, h * j[0]), (w * (1 + j[1]), h), (w * j[2], h * (1 + j[3]))]
    elif kind == "l_shape":
        bw, bh = w * float(rng.uniform(0.25, 0.45)), h * float(rng.uniform(0.25, 0.45))
        pts = [(0.0, 0.0), (w, 0.0), (w, h - bh), (w - bw, h - bh), (w - bw, h), (0.0, h)]
    else:
        pts = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    field = Polygon(pts)
    inner = field.buffer(-8.0)
    angle = PASS_ANGLES_DEG[int(rng.integers(len(PASS_ANGLES_DEG)))]
    rp, rz = float(rng.uniform(1.5, 3.5)), float(rng.uniform(1.0, 4.0))
    safety = float(rng.choice([0.0, 0.25, 0.5, 1.0]))
    speed = float(rng.uniform(3.0, 6.0))
    shapes = [SHAPES[int(k)] for k in rng.integers(len(SHAPES), size=int(rng.integers(1, 4)))]
    taken: list[Polygon] = []
    obstacles: list[str] = []
    holes: list[list[tuple[float, float]]] = []
    for i, shape in enumerate(shapes):
        for _ in range(50):
            c = (float(rng.uniform(*inner.bounds[0::2])), float(rng.uniform(*inner.bounds[1::2])))
            ring, line, width = _shape(rng, shape, c)
            poly = LineString(line).buffer(width / 2.0, cap_style="flat") if line else Polygon(ring)
            if inner.contains(poly) and not any(poly.buffer(2.0 * rz + 4.0).intersects(t) for t in taken):
                break
        else:
            continue
        taken.append(poly)
        name = f"{shape}{i + 1}"
        if shape.endswith("_hole"):
            holes.append(ring)
        elif line:
            obstacles += ["[[obstacles]]", f'name = "{name}"', "line = " + _coords(line), f"width = {width:.3f}"]
        else:
            obstacles += ["[[obstacles]]", f'name = "{name}"', "polygon = " + _coords(ring)]
    trees = 0
    for _ in range(int(rng.integers(0, 7))):
        c = (float(rng.uniform(*inner.bounds[0::2])), float(rng.uniform(*inner.bounds[1::2])))
        r = float(rng.uniform(0.3, 2.5))
        if inner.contains(Point(c)) and not any(Point(c).buffer(r + 1.0).intersects(t) for t in taken):
            trees += 1
            obstacles += [
                "[[obstacles]]",
                f'name = "t{trees}"',
                f"center = [{c[0]:.4f}, {c[1]:.4f}]",
                f"radius = {r:.3f}",
            ]
    toml, side = _mission_text(pts, holes, angle, rp, speed, rz, safety, obstacles)
    layout = "+".join(sorted({s for s in shapes})) if taken else "none"
    return RandomField(seed, kind, layout, len(taken) + trees, toml, side)


def _shape(
    rng: np.random.Generator, shape: str, c: tuple[float, float]
) -> tuple[list[tuple[float, float]], list[tuple[float, float]], float]:
    """(ring, line, width) of one polygon obstacle or hole at ``c``: a ring, or a line and its width."""
    a = float(rng.uniform(0, math.pi))
    ca, sa = math.cos(a), math.sin(a)

    def rot(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
        return [(c[0] + x * ca - y * sa, c[1] + x * sa + y * ca) for x, y in pts]

    if shape in ("ditch", "hedge"):
        length = float(rng.uniform(20, 80))
        width = float(rng.uniform(1.0, 4.0)) if shape == "ditch" else float(rng.uniform(0.5, 2.0))
        bend = float(rng.uniform(-0.3, 0.3)) * length if rng.random() < 0.4 else 0.0
        line = rot(
            [(-length / 2, 0.0), (0.0, bend), (length / 2, 0.0)] if bend else [(-length / 2, 0.0), (length / 2, 0.0)]
        )
        return [], line, width
    if shape == "l_building":
        bw, bh = float(rng.uniform(12, 30)), float(rng.uniform(12, 30))
        t = float(rng.uniform(4, 10))
        ring = [(0.0, 0.0), (bw, 0.0), (bw, t), (t, t), (t, bh), (0.0, bh)]
        return rot([(x - bw / 2, y - bh / 2) for x, y in ring]), [], 0.0
    if shape in ("pond", "pond_hole"):
        k = int(rng.integers(6, 11))
        radii = rng.uniform(4.0, 12.0) * rng.uniform(0.7, 1.0, k)
        ring = [
            (float(r * math.cos(2 * math.pi * i / k)), float(r * math.sin(2 * math.pi * i / k)))
            for i, r in enumerate(radii)
        ]
        return rot(ring), [], 0.0
    bw, bh = float(rng.uniform(4, 25)), float(rng.uniform(3, 15))
    return rot([(-bw / 2, -bh / 2), (bw / 2, -bh / 2), (bw / 2, bh / 2), (-bw / 2, bh / 2)]), [], 0.0


def _geojson(pts: list[tuple[float, float]], holes: list[list[tuple[float, float]]]) -> str:
    """The field with its holes as a GeoJSON Feature in lon/lat (rings closed)."""
    frame = LocalFrame(*_ORIGIN)

    def ring(r: list[tuple[float, float]]) -> list[list[float]]:
        ll = frame.to_geo(np.array(r + [r[0]]))
        return [[float(lon), float(lat)] for lat, lon in ll]

    geom = {"type": "Polygon", "coordinates": [ring(pts)] + [ring(h) for h in holes]}
    return json.dumps({"type": "Feature", "properties": {"role": "field"}, "geometry": geom})


def _coords(pts: list[tuple[float, float]]) -> str:
    return "[" + ", ".join(f"[{x:.3f}, {y:.3f}]" for x, y in pts) + "]"
