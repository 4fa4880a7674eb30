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
from shapely.geometry import Point, Polygon

from .geo import LocalFrame

__all__ = ["RandomField", "random_field", "KINDS"]

KINDS = ("rectangle", "skewed", "l_shape", "u_shape", "holed")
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
    ]
    for i, c in enumerate(centres):
        r = float(rng.uniform(0.3, 3.0))
        lines += ["[[obstacles]]", f'name = "o{i + 1}"', f"center = [{c[0]:.4f}, {c[1]:.4f}]", f"radius = {r:.3f}"]
    return RandomField(seed, kind, layout, len(centres), "\n".join(lines) + "\n", side)


_ORIGIN = (48.1, 11.5, 500.0)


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
