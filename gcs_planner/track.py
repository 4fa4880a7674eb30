"""A flown track (CSV: time, lat, lon, alt, speed, spraying) and what it says about the flight."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from .core.coverage import measure_coverage, target_area
from .core.obstacles import Zone
from .core.segments import Line
from .errors import InputError

__all__ = ["Track", "ZoneClearance", "flown_clearance", "read_track", "track_summary", "zone_clearance"]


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
    # true coverage of what was flown: the swath along each spraying step of the track
    problem = spec.problem()
    target = target_area(problem.field, problem.zones, spec.hole_polygons())
    keep = np.flatnonzero(both & (step > 1e-6))
    pieces = [(0, Line((float(xy[i, 0]), float(xy[i, 1])), (float(xy[i + 1, 0]), float(xy[i + 1, 1])))) for i in keep]
    if pieces:
        cov = measure_coverage(problem.field, target, pieces, problem.spray_radius_m)
        out["coverage_pct"] = cov.coverage_pct
        out["skip_area_m2"] = cov.skip_area_m2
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


def zone_clearance(track: Track, spec: Any) -> list[ZoneClearance]:
    """Flown clearance from each of the mission's zones: obstacle radius + safety distance, *without*
    the tracking margin or the corner allowance, so that a clearance >= ``tracking_margin_m`` is the requirement."""
    frame = spec.frame()
    if frame is None or len(track.t_s) == 0:
        return []
    bare = replace(spec, vehicle=replace(spec.vehicle, tracking_margin_m=0.0, corner_allowance_m=0.0))
    return flown_clearance(frame.to_local(track.latlon), track.t_s, bare.zones())
