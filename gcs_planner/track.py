"""A flown track (CSV: time, lat, lon, alt, speed, spraying) and what it says about the flight."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .core.coverage import measure_coverage, target_area
from .core.segments import Line
from .errors import InputError

__all__ = ["Track", "read_track", "track_summary"]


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
