"""Pictures of a plan (matplotlib, headless): field, zones, passes, route by speed, skip and overlap."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: no display on CI or servers

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Patch  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402
from shapely.geometry.base import BaseGeometry  # noqa: E402

from .core.coverage import Coverage  # noqa: E402
from .core.obstacles import hugged_circle, is_small  # noqa: E402
from .core.planner import Problem  # noqa: E402
from .core.route import Route  # noqa: E402
from .fileio import atomic_path  # noqa: E402

__all__ = ["plot_plan"]

SKIP_COLOUR, OVERLAP_COLOUR, SPRAY_COLOUR = "#e8432e", "#7b3fbf", "#1f8a8a"


def _fill(ax: Any, geom: BaseGeometry, **kw: Any) -> None:
    for part in shapely.get_parts(geom):
        if part.geom_type != "Polygon" or part.is_empty:
            continue
        xs, ys = part.exterior.xy
        ax.fill(xs, ys, **kw)
        for hole in part.interiors:
            hx, hy = hole.xy
            ax.fill(hx, hy, color="white", lw=0)


def _outline(ax: Any, geom: BaseGeometry, **kw: Any) -> None:
    for part in shapely.get_parts(geom):
        if part.geom_type == "Polygon":
            ax.plot(*part.exterior.xy, **kw)
            for hole in part.interiors:
                ax.plot(*hole.xy, **kw)


def _scale_bar(ax: Any, bounds: tuple[float, float, float, float]) -> None:
    x0, y0, x1, y1 = bounds
    span = x1 - x0
    nice = 10 ** math.floor(math.log10(max(span / 4, 1e-9)))
    length = next(m * nice for m in (5, 2, 1) if m * nice <= span / 4)
    bx, by = x0 + 0.04 * span, y0 - 0.06 * (y1 - y0)
    ax.plot([bx, bx + length], [by, by], color="black", lw=3, solid_capstyle="butt")
    ax.text(bx + length / 2, by, f"{length:g} m\n", ha="center", va="bottom", fontsize=8)


def plot_plan(path: str | Path, problem: Problem, route: Route, coverage: Coverage, title: str) -> None:
    """Write the picture to ``path`` (.png or .svg), atomically."""
    fig, ax = plt.subplots(figsize=(8.5, 8.5), dpi=110)
    area = problem.flight_area
    _fill(ax, area, color="#f2f2f2", lw=0, zorder=0)
    _fill(ax, problem.field, color="#d8efc9", lw=0, zorder=1)
    _outline(ax, problem.field, color="#3c7a2b", lw=1.2, zorder=2)
    _outline(ax, area, color="#999999", lw=0.8, ls="--", zorder=2)
    _fill(ax, coverage.skip, color=SKIP_COLOUR, alpha=0.85, lw=0, zorder=3)
    _fill(ax, coverage.overlap, color=OVERLAP_COLOUR, alpha=0.45, lw=0, zorder=3)
    rz = problem.turn_radius_m
    for z in problem.zones:
        if z.outline is not None:  # a polygon zone: its keep-out outline
            ax.add_patch(MplPolygon(z.outline, facecolor="#8a5a2b", edgecolor="#4a2a0b", alpha=0.6, lw=0.8, zorder=4))
            continue
        ax.add_patch(
            Circle(z.center, z.radius_m, facecolor="#8a5a2b", edgecolor="#4a2a0b", alpha=0.6, lw=0.8, zorder=4)
        )
        if is_small(z.radius_m, rz) and z.name in route.plan.avoided:  # the paper's O_i1 / O_i2 model circles
            ux, uy = math.cos(problem.pass_angle_rad), math.sin(problem.pass_angle_rad)
            for side in (1, -1):
                tc, rho = hugged_circle(0.0, z.radius_m, side, rz)
                c = (z.center[0] - uy * tc, z.center[1] + ux * tc)
                ax.add_patch(Circle(c, rho, fill=False, edgecolor="#4a2a0b", ls=":", lw=0.7, zorder=4))
    for pp in route.plan.passes:
        p = pp.pass_
        ax.plot([p.start[0], p.end[0]], [p.start[1], p.end[1]], color="#3c7a2b", lw=0.5, ls=(0, (4, 4)), zorder=5)
    # the route: coloured by speed where spraying, grey where not
    segs, speeds, dry = [], [], []
    for r in route.segments:
        pts = np.vstack([r.segment.sample(0.05), [r.segment.end]])
        pieces = np.stack([pts[:-1], pts[1:]], axis=1)
        if r.spraying:
            segs.append(pieces)
            speeds.append(np.full(len(pieces), r.speed_m_s))
        else:
            dry.append(pieces)
    vmin = min(r.speed_m_s for r in route.segments)
    vmax = max(r.speed_m_s for r in route.segments)
    if dry:
        dry_lines = LineCollection(list(np.concatenate(dry)), colors="#555555", lw=1.0, linestyles="--", zorder=6)
        ax.add_collection(dry_lines)
    spray_label = "spraying"
    if segs:
        if vmax - vmin > 1e-6:
            lc = LineCollection(
                list(np.concatenate(segs)), array=np.concatenate(speeds), cmap="viridis", lw=2.2, zorder=7
            )
            lc.set_clim(vmin, vmax)
            cb = fig.colorbar(lc, ax=ax, fraction=0.035, pad=0.02)
            cb.set_label("commanded speed (m/s)")
        else:  # one speed throughout: no colour scale to read
            lc = LineCollection(list(np.concatenate(segs)), colors=SPRAY_COLOUR, lw=2.2, zorder=7)
            spray_label = f"spraying at {vmax:g} m/s"
        ax.add_collection(lc)
    turns = [r for r in route.segments if r.kind == "turn"]
    if turns and min(r.speed_m_s for r in turns) < route.limits.speed_m_s - 1e-9:
        slow = np.concatenate(
            [
                np.stack(
                    [
                        np.vstack([r.segment.sample(0.05), [r.segment.end]])[:-1],
                        np.vstack([r.segment.sample(0.05), [r.segment.end]])[1:],
                    ],
                    axis=1,
                )
                for r in turns
                if r.speed_m_s < route.limits.speed_m_s - 1e-9
            ]
        )
        ax.add_collection(LineCollection(list(slow), colors="#d98c00", lw=1.6, zorder=6))
    ax.plot(*route.home, marker="^", color="black", ms=8, zorder=8)
    legend = [
        Patch(facecolor="#d8efc9", edgecolor="#3c7a2b", label="field"),
        Patch(facecolor="#f2f2f2", edgecolor="#999999", ls="--", label="flight area"),
        Patch(facecolor="#8a5a2b", alpha=0.6, label="obstacle zone"),
        Line2D([], [], color="#4a2a0b", ls=":", label="small-obstacle model"),
        Line2D([], [], color="#3c7a2b", ls=(0, (4, 4)), lw=0.8, label="pre-planned pass"),
        Line2D([], [], color=SPRAY_COLOUR, lw=2.2, label=spray_label),
        Line2D([], [], color="#555555", ls="--", label="not spraying (turns, transit)"),
        Line2D([], [], color="#d98c00", lw=1.6, label="slowed turn"),
        Patch(facecolor=SKIP_COLOUR, alpha=0.85, label=f"skip {coverage.skip_area_m2:.1f} m²"),
        Patch(facecolor=OVERLAP_COLOUR, alpha=0.45, label=f"overlap {coverage.overlap_area_m2:.1f} m²"),
        Line2D([], [], marker="^", color="black", ls="", label="home"),
    ]
    ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.18, 1.0), fontsize=8, frameon=False)
    b = area.bounds
    pad = 0.08 * max(b[2] - b[0], b[3] - b[1])
    ax.set_xlim(b[0] - pad * 0.3, b[2] + pad * 0.3)
    ax.set_ylim(b[1] - pad, b[3] + pad * 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    _scale_bar(ax, (b[0], b[1], b[2], b[3]))
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    suffix = Path(path).suffix.lower()
    try:
        with atomic_path(path, suffix) as tmp:
            fig.savefig(tmp, format=suffix.lstrip(".") or "png", bbox_inches="tight")
    finally:
        plt.close(fig)
