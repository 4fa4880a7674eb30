"""A flown track (CSV: time, lat, lon, alt, speed, spraying) and what it says about the flight."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .core.coverage import footprint, footprints, target_area, union_of
from .core.obstacles import Zone
from .core.segments import Line
from .core.sorties import SortieJob
from .errors import InputError

__all__ = [
    "FlownCover",
    "Seam",
    "job_seams",
    "planned_swaths",
    "seam_cover",
    "Track",
    "ZoneClearance",
    "boom_swath",
    "flown_clearance",
    "flown_cover",
    "read_track",
    "sortie_runs",
    "spray_runs",
    "track_summary",
    "zone_clearance",
]


@dataclass(frozen=True, slots=True)
class Track:
    t_s: np.ndarray
    latlon: np.ndarray  # (N, 2)
    alt_m: np.ndarray
    speed_m_s: np.ndarray
    spraying: np.ndarray  # bool


def read_track(path: str | Path) -> Track:
    """Read a track CSV written by the simulator (``--track``)."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputError(str(path), "file", f"cannot read ({exc.strerror or exc})") from None
    try:
        arr = np.array(
            [
                [
                    float(r["time_s"]),
                    float(r["lat_deg"]),
                    float(r["lon_deg"]),
                    float(r["alt_m"]),
                    float(r["speed_m_s"]),
                    float(r["spraying"]),
                ]
                for r in rows
            ]
        ).reshape(-1, 6)
    except (KeyError, ValueError):
        raise InputError(
            str(path), "columns", "expected time_s, lat_deg, lon_deg, alt_m, speed_m_s, spraying"
        ) from None
    return Track(arr[:, 0], arr[:, 1:3], arr[:, 3], arr[:, 4], arr[:, 5] > 0.5)


def boom_swath(xy: np.ndarray, spraying: np.ndarray, spray_radius_m: float) -> BaseGeometry:
    """The ground the boom (2 r_p wide, square to the track) sweeps while spraying, from track points.

    Between two consecutive spraying points the boom moves from one position to the next: the
    swath is the quadrilateral joining the two boom positions. (Flat-ended rectangles per step, as
    for planned lines, would leave a wedge of r_p^2 x turn / 2 on the outside of every bend:
    ``r_p^2 / 2`` per radian of turn flown, however fine the track.) The heading at a point is the
    direction between its neighbours; a point where the vehicle hovers keeps the last heading.
    """
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    on = np.asarray(spraying, dtype=bool).reshape(-1)
    if len(pts) < 2:
        return Polygon()
    d = np.zeros_like(pts)
    d[1:-1] = pts[2:] - pts[:-2]
    d[0], d[-1] = pts[1] - pts[0], pts[-1] - pts[-2]
    moving = np.hypot(d[:, 0], d[:, 1]) > 1e-6
    last = np.where(moving, np.arange(len(pts)), 0)
    np.maximum.accumulate(last, out=last)
    h = np.arctan2(d[last, 1], d[last, 0])
    n = np.column_stack((-np.sin(h), np.cos(h))) * spray_radius_m
    left, right = pts + n, pts - n
    step = np.flatnonzero(on[1:] & on[:-1])
    if not len(step):
        return Polygon()
    rings = np.stack([left[step], left[step + 1], right[step + 1], right[step]], axis=1)
    quads = shapely.polygons(rings)
    bad = ~shapely.is_valid(quads)
    if bad.any():  # the boom's inner end went backwards (a turn tighter than r_p): the swept triangles
        quads[bad] = shapely.make_valid(quads[bad])
    kept = quads[shapely.area(quads) > 0]
    return union_of(kept) if len(kept) else Polygon()


def sortie_runs(track: Track) -> list[slice]:
    """The track cut into flights: each from a take-off to the landing after it."""
    up = track.alt_m > 0.05
    if not up.any():
        return []
    edges = np.flatnonzero(np.diff(up.astype(np.int8)))
    starts = [0] + list(edges + 1)
    out = []
    for a, b in zip(starts, starts[1:] + [len(up)]):
        if up[a:b].any():
            out.append(slice(max(0, a - 1), min(len(up), b + 1)))
    return out


def spray_runs(xy: np.ndarray, track: Track, flight: slice, max_alt_m: float) -> tuple[np.ndarray, float]:
    """The spray-on runs of one flight of ``track`` while on the mission (at most ``max_alt_m`` up:
    a failsafe RTL climbs first), as (k, 2, 2) first and last points (``xy``: the track in local
    metres), and the longest step between two track points of the flight (its sampling)."""
    pts, on = xy[flight], track.spraying[flight] & (track.alt_m[flight] <= max_alt_m)
    if not on.any():
        return np.zeros((0, 2, 2)), 0.0
    edges = np.flatnonzero(np.diff(on.astype(np.int8))) + 1
    runs = [r for r in np.split(np.arange(len(on)), edges) if on[r[0]]]
    ends = np.array([[pts[r[0]], pts[r[-1]]] for r in runs])
    both = on[1:] & on[:-1]
    step = float(np.hypot(*np.diff(pts, axis=0).T)[both].max()) if both.any() else 0.0
    return ends, step


@dataclass(frozen=True, slots=True)
class FlownCover:
    """The flown swath against the target: covered and twice-sprayed areas, per flight and in all."""

    target_m2: float
    covered_m2: float
    flights: tuple[BaseGeometry, ...]  # each flight's swath on the target
    between_flights_m2: float  # target sprayed by two flights (a double dose across a breakpoint)

    @property
    def coverage_pct(self) -> float:
        return 100.0 * self.covered_m2 / self.target_m2 if self.target_m2 > 0 else 0.0

    @property
    def skip_area_m2(self) -> float:
        return max(0.0, self.target_m2 - self.covered_m2)


def flown_cover(track: Track, spec: Any) -> FlownCover:
    """Coverage of the flown track (every flight, union) over the field less zones and holes."""
    problem = spec.problem()
    target = target_area(problem.field, problem.zones, spec.hole_polygons())
    xy = spec.frame().to_local(track.latlon)
    flights = []
    for run in sortie_runs(track) or [slice(0, len(xy))]:
        swath = boom_swath(xy[run], track.spraying[run], problem.spray_radius_m)
        flights.append(shapely.intersection(swath, target) if not swath.is_empty else Polygon())
    union = union_of(flights) if flights else Polygon()
    covered = float(union.area)
    return FlownCover(float(target.area), covered, tuple(flights), float(sum(f.area for f in flights)) - covered)


@dataclass(frozen=True, slots=True)
class Seam:
    """A breakpoint between flight ``flight`` and the next, inside a pass, and the pass's strip
    around it (``reach_m`` either way): what no flight sprayed, and what both sprayed."""

    flight: int  # from 0: the flight that ends here
    x_m: float
    y_m: float
    skipped_m2: float
    twice_m2: float

    def to_json(self) -> dict[str, Any]:
        return {
            "flight": self.flight,
            "x_m": round(self.x_m, 2),
            "y_m": round(self.y_m, 2),
            "skipped_m2": round(self.skipped_m2, 4),
            "twice_m2": round(self.twice_m2, 4),
        }


def job_seams(job: SortieJob) -> list[tuple[int, tuple[float, float], tuple[float, float]]]:
    """Each breakpoint inside a pass: (the sortie that ends there, from 0; the point; the pass's
    direction), where a sortie's spray stops and the next one's starts (pass ends are no seams)."""
    out = []
    s = job.sorties
    for k in range(len(s) - 1):
        if abs(s[k].work_m[1] - s[k + 1].work_m[0]) > 1e-6:
            continue  # the next sortie starts at the next pass
        last = [r.segment for r in s[k].route.segments if r.spraying][-1]
        if not isinstance(last, Line):
            continue
        (x0, y0), (x1, y1) = last.start, last.end
        n = math.hypot(x1 - x0, y1 - y0)
        out.append((k, (x1, y1), ((x1 - x0) / n, (y1 - y0) / n)))
    return out


def planned_swaths(job: SortieJob, spray_radius_m: float) -> list[BaseGeometry]:
    """Each sortie's planned swath (the coverage module's exact footprints of its spraying pieces)."""
    out = []
    for s in job.sorties:
        pieces = [r.segment for r in s.route.segments if r.spraying and r.segment.length_m > 1e-9]
        out.append(union_of(footprints(pieces, spray_radius_m)) if pieces else Polygon())
    return out


def seam_cover(
    swaths: Sequence[BaseGeometry],
    seams: Sequence[tuple[int, tuple[float, float], tuple[float, float]]],
    target: BaseGeometry,
    spray_radius_m: float,
    reach_m: float = 10.0,
) -> list[Seam]:
    """At each seam (``job_seams``), the pass's strip within ``reach_m`` of the breakpoint on the
    target: the area none of ``swaths`` (one per flight, in order) covers, and the area both the
    flight ending there and the next one cover."""
    everything = union_of(list(swaths)) if len(swaths) else Polygon()
    out = []
    for k, (x, y), (ux, uy) in seams:
        line = Line((x - reach_m * ux, y - reach_m * uy), (x + reach_m * ux, y + reach_m * uy))
        strip = shapely.intersection(footprint(line, spray_radius_m), target)
        skipped = shapely.difference(strip, everything).area
        twice = (
            shapely.intersection(shapely.intersection(strip, swaths[k]), swaths[k + 1]).area
            if k + 1 < len(swaths)
            else 0.0
        )
        out.append(Seam(k, x, y, float(skipped), float(twice)))
    return out


def track_summary(track: Track, spec: Any = None) -> dict[str, Any]:
    """Flown length and time, and the sprayed length; coverage when a mission spec gives the field."""
    out: dict[str, Any] = {"flown_length_m": 0.0, "flight_time_s": 0.0, "sprayed_length_m": 0.0, "coverage_pct": None}
    if len(track.t_s) < 2 or spec is None or spec.frame() is None:
        return out
    xy = spec.frame().to_local(track.latlon)
    step = np.hypot(*np.diff(xy, axis=0).T)
    moving = np.flatnonzero(track.speed_m_s > 0)
    out["flown_length_m"] = float(step.sum())
    out["flight_time_s"] = float(track.t_s[moving[-1]] - track.t_s[moving[0]]) if len(moving) else 0.0
    both = track.spraying[1:] & track.spraying[:-1]
    out["sprayed_length_m"] = float(step[both].sum())
    if both.any():  # true coverage of what was flown: the boom's swath along the track
        cov = flown_cover(track, spec)
        out["coverage_pct"] = cov.coverage_pct
        out["skip_area_m2"] = cov.skip_area_m2
        out["covered_ha"] = cov.covered_m2 / 10_000.0
        out["twice_between_flights_m2"] = cov.between_flights_m2
    return out


@dataclass(frozen=True, slots=True)
class ZoneClearance:
    """How close a flown track came to one zone: ``clearance_m`` < 0 means it flew that deep inside."""

    zone: str
    clearance_m: float  # distance from the track to the zone's circle (m)
    x_m: float  # the track's closest point to the zone's centre, local ENU
    y_m: float
    t_s: float  # when it was there (interpolated along the closest segment)

    def to_json(self) -> dict[str, Any]:
        return {
            "zone": self.zone,
            "clearance_m": round(self.clearance_m, 4),
            "x_m": round(self.x_m, 3),
            "y_m": round(self.y_m, 3),
            "t_s": round(self.t_s, 2),
        }


def flown_clearance(xy: np.ndarray, t_s: np.ndarray, zones: Sequence[Zone]) -> list[ZoneClearance]:
    """The least distance from the polyline ``xy`` (N, 2; local metres) to each zone's circle.

    Exact on every segment of the polyline (the closest point of each segment to the zone's
    centre), vectorised over segments; ``t_s`` (N,) dates the points.

    Examples
    --------
    >>> xy = np.array([[0.0, -5.0], [0.0, 5.0]])
    >>> c = flown_clearance(xy, np.array([0.0, 10.0]), [Zone("pole", (3.0, 0.0), 2.0)])[0]
    >>> round(c.clearance_m, 6), round(c.y_m, 6), round(c.t_s, 6)
    (1.0, 0.0, 5.0)
    """
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    times = np.asarray(t_s, dtype=float).reshape(-1)
    if len(pts) == 0 or len(times) != len(pts):
        raise ValueError(f"xy and t_s must be non-empty and of one length, got {len(pts)} and {len(times)}")
    if len(pts) == 1:
        pts, times = np.vstack([pts, pts]), np.concatenate([times, times])
    a, d = pts[:-1], np.diff(pts, axis=0)
    dd = np.einsum("ij,ij->i", d, d)
    out = []
    for z in zones:
        if z.outline is not None:  # a polygon zone: the distance to its outline (negative: inside)
            out.append(_outline_clearance(pts, times, z))
            continue
        c = np.asarray(z.center, dtype=float)
        u = np.divide(np.einsum("ij,ij->i", c - a, d), dd, out=np.zeros_like(dd), where=dd > 0)
        u = np.clip(u, 0.0, 1.0)
        near = a + u[:, None] * d
        dist = np.hypot(*(near - c).T)
        k = int(np.argmin(dist))
        t = float(times[k] + u[k] * (times[k + 1] - times[k]))
        out.append(ZoneClearance(z.name, float(dist[k]) - z.radius_m, float(near[k, 0]), float(near[k, 1]), t))
    return out


def _outline_clearance(pts: np.ndarray, times: np.ndarray, z: Zone) -> ZoneClearance:
    outline = shapely.Polygon(z.outline)
    line = shapely.LineString(pts)
    if outline.intersects(line):
        inside = shapely.segmentize(shapely.intersection(line, outline), 0.05)
        cand = shapely.points(shapely.get_coordinates(inside))
        depth = shapely.distance(outline.exterior, cand)
        near_pt, clearance = cand[int(np.argmax(depth))], -float(depth.max())
    else:
        near_pt, clearance = shapely.get_point(shapely.shortest_line(line, outline), 0), float(outline.distance(line))
    s = float(line.project(near_pt))
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    t = float(np.interp(s, along, times))
    return ZoneClearance(z.name, clearance, float(shapely.get_x(near_pt)), float(shapely.get_y(near_pt)), t)


def zone_clearance(track: Track, spec: Any, *, above: bool = False) -> list[ZoneClearance]:
    """Flown clearance from each of the mission's zones: obstacle radius + safety distance, *without*
    the tracking margin or the corner allowance, so that a clearance >= ``tracking_margin_m`` is the requirement.

    Measured on the track flown at the mission's altitude (up to 1 m above it); ``above=True``
    measures the rest instead (a failsafe RTL climbs to RTL_ALT and flies straight home over the
    zones), which only obstacles lower than that altitude allow.
    """
    frame = spec.frame()
    if frame is None or len(track.t_s) == 0:
        return []
    bare = replace(spec, vehicle=replace(spec.vehicle, tracking_margin_m=0.0, corner_allowance_m=0.0))
    zones = bare.zones()
    xy = frame.to_local(track.latlon)
    high = track.alt_m > spec.vehicle.altitude_m + 1.0
    keep = high if above else ~high
    edges = np.flatnonzero(np.diff(keep.astype(np.int8))) + 1
    runs = [r for r in np.split(np.arange(len(keep)), edges) if len(r) and keep[r[0]]]
    if not runs or not zones:
        return []
    best: dict[str, ZoneClearance] = {}
    for r in runs:
        for c in flown_clearance(xy[r], track.t_s[r], zones):
            if c.zone not in best or c.clearance_m < best[c.zone].clearance_m:
                best[c.zone] = c
    return [best[z.name] for z in zones if z.name in best]
