"""One random field through the whole job, checked as the safety corpus checks it (tests and bench)."""

from __future__ import annotations

import math
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from .core.obstacles import Zone
from .core.outline_distance import outline_clearance
from .corpus import RandomField, random_field, random_polygon_field
from .errors import GcsPlannerError
from .mission.convert import waypoint_xy
from .mission.validate import validate_bundle
from .pipeline import checks_for, plan_mission
from .spec import load_mission

__all__ = ["Outcome", "check_field", "check_polygon_field", "check_random"]

# Item budgets are the sortie issue's business: the corpus looks at geometry and turns only.
_CAPACITY = (
    "mission_capacity = 100000\nfence_capacity = 100000\nmax_fence_vertices = 100000\nmax_fence_circles = 100000"
)


@dataclass(frozen=True, slots=True)
class Outcome:
    """What became of one random field."""

    seed: int
    kind: str
    layout: str
    obstacles: int
    status: str  # planned | refused | violation
    route_clearance_m: float  # smallest distance from the route to a zone edge (inf: none near)
    leg_clearance_m: float  # the same for the mission's legs after densification and degE7 rounding
    detail: str  # the refusal's message or the findings


def check_field(seed: int, headland_passes: int = 0) -> Outcome:
    """Plan random field ``seed`` (with ``headland_passes`` rounds) and check the route and the
    mission against every zone."""
    return check_random(random_field(seed), headland_passes)


def check_polygon_field(seed: int, headland_passes: int = 0) -> Outcome:
    """``check_field`` for the random field ``seed`` with polygon obstacles and holes."""
    return check_random(random_polygon_field(seed), headland_passes)


def check_random(rf: RandomField, headland_passes: int = 0) -> Outcome:
    """Plan the random mission ``rf`` and check the route and the mission against every zone."""
    seed = rf.seed
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"field_{seed}.toml"
        field = _CAPACITY + "\n[field]" + (f"\nheadland_passes = {headland_passes}" if headland_passes else "")
        path.write_text(rf.toml.replace("[field]", field, 1))
        for name, text in rf.side_files.items():
            (Path(tmp) / name).write_text(text)
        try:
            with warnings.catch_warnings():  # implausible-input warnings: the corpus means them
                warnings.simplefilter("ignore")
                spec = load_mission(path)
            planned = plan_mission(spec, coverage=False)
        except GcsPlannerError as exc:
            return Outcome(seed, rf.kind, rf.layout, rf.obstacles, "refused", math.inf, math.inf, str(exc))
    zones = spec.problem().zones
    round_zones = [z for z in zones if z.outline is None]
    route_gap = min(
        (r.segment.distance_to(z.center) - z.radius_m for r in planned.route.segments for z in round_zones),
        default=math.inf,
    )
    segs = [r.segment for r in planned.route.segments]
    route_gap = min([route_gap] + [outline_clearance(segs, Polygon(z.outline)) for z in zones if z.outline is not None])
    leg_gap = math.inf
    findings: list[str] = []
    frame = spec.frame()
    if planned.bundle is not None and frame is not None:
        findings = [str(f) for f in validate_bundle(planned.bundle, checks_for(spec))]
        xy = waypoint_xy(list(planned.bundle.mission), frame)
        leg_gap = min((_leg_gap(xy, z.center, z.radius_m) for z in round_zones), default=math.inf)
        leg_gap = min([leg_gap] + [_outline_gap(xy, z) for z in zones if z.outline is not None])
    bad = route_gap < -1e-6 or bool(findings)
    return Outcome(
        seed,
        rf.kind,
        rf.layout,
        rf.obstacles,
        "violation" if bad else "planned",
        route_gap,
        leg_gap,
        "; ".join(findings),
    )


def _outline_gap(xy: np.ndarray, zone: Zone) -> float:
    """Smallest distance from the polyline through ``xy`` to a polygon zone (negative: how deep inside)."""
    outline = Polygon(zone.outline)
    line = LineString(xy)
    if not outline.intersects(line):
        return float(outline.distance(line))
    inside = shapely.segmentize(outline.intersection(line), 0.01)
    return -float(shapely.distance(outline.exterior, shapely.points(shapely.get_coordinates(inside))).max())


def _leg_gap(xy: np.ndarray, center: tuple[float, float], radius: float) -> float:
    """Smallest distance from the legs through ``xy`` to the edge of a zone (negative: inside)."""
    a, b = xy[:-1], xy[1:]
    d = b - a
    den = np.maximum((d * d).sum(axis=1), 1e-18)
    t = np.clip(((np.asarray(center) - a) * d).sum(axis=1) / den, 0.0, 1.0)
    p = a + t[:, None] * d
    return float(np.hypot(p[:, 0] - center[0], p[:, 1] - center[1]).min() - radius) if len(a) else math.inf
