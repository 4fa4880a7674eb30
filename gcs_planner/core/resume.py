"""Resuming an interrupted sortie where its spray stopped (pure: no I/O).

Where the spray stopped comes from the last item reached (``mission.sorties.sprayed_at_item``) or,
exactly, from a flown track (``spray_stop``). The resumed sortie is built like any sortie of the
split (``SortieBuilder.build_span``): entered
on the pass's line with the same run-in, spraying from the breakpoint to the end of the work it
finishes, and back to the refill point.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from .planner import Problem
from .route import Route
from .segments import points_along
from .sorties import Application, Sortie, SortieBuilder, SortieLimits, refill_point
from .work import distances_along, sprayed_before

__all__ = ["Resumed", "SprayStop", "resume_after", "spray_stop"]

_EPS = 1e-6


@dataclass(frozen=True, slots=True)
class Resumed:
    """The sortie finishing an interrupted one; ``at_m``: the work distance its spray starts at,
    ``entry_m``: where it joins the route (the run-in between is flown dry); ``over``: the limits
    it exceeds (the transit to a breakpoint far from the refill point can make it longer)."""

    sortie: Sortie
    at_m: float
    entry_m: float
    over: tuple[str, ...]


def resume_after(
    route: Route,
    problem: Problem,
    limits: SortieLimits,
    sprayed_m: float,
    *,
    start_m: float = 0.0,
    end_m: float | None = None,
    number: int = 1,
    refill: tuple[float, float] | None = None,
    application: Application | None = None,
    count_items: Callable[[Route], int] | None = None,
) -> Resumed:
    """The sortie that finishes the work from ``start_m`` to ``end_m`` (work distances, metres from
    the first pass's start; default the whole job) after its first ``sprayed_m`` metres of spray
    are on the ground.

    Its spray starts exactly where the flown spray stopped, entered on the pass's line with the
    run-in a sortie split inside a pass has (``SortieBuilder.entry``), so the two together spray what
    the unbroken route does: no gap, no double dose. Raises PlanningError when nothing is left.
    """
    if not sprayed_m >= 0:
        raise ValueError(f"sprayed_m must be >= 0, got {sprayed_m!r}")
    sp = SortieBuilder(route, problem, refill_point(route, problem, refill), limits, application, count_items)
    w = sp.work
    e = w.total_m if end_m is None else end_m
    done = float(w.sprayed(np.array([start_m]))[0]) + sprayed_m
    s = w.spray_resumes_at(done)
    if s is None or s >= e - _EPS:
        raise PlanningError(f"nothing is left to spray after {sprayed_m:.1f} m of spray", key="--from-item")
    sortie = sp.build_span(number, s, e, w.piece_at(e - _EPS))
    over = sp.fits(sortie)
    exceeded = tuple(
        name for name, v in (("litres", over.litres), ("flight time", over.seconds), ("items", over.items)) if v > 1e-9
    )
    return Resumed(sortie, s, sp.entry(s)[1], exceeded)


@dataclass(frozen=True, slots=True)
class SprayStop:
    """Where a flown spray stopped on the route it flew: ``sprayed_m`` metres of spray on the
    ground, ``flown_m`` route metres flown; ``x_m``, ``y_m``: the last sprayed track point; ``off_m``:
    its distance from the route; ``snapped``: it was within a track step of a planned switch-off, so
    the stretch is taken as finished."""

    sprayed_m: float
    flown_m: float
    x_m: float
    y_m: float
    off_m: float
    snapped: bool


def spray_stop(route: Route, runs: np.ndarray, tol_m: float, loose_m: float, step_m: float) -> SprayStop:
    """Where the spray stopped, from the spray-on runs of a flown track.

    ``runs`` (k, 2, 2) holds the first and the last point of each run of track points with the
    spray on (local metres, in the order flown, before any RTL). The runs are followed along
    the route in order (``distances_along``; each point within ``loose_m``, at most half the pass
    spacing so that a neighbouring pass is never taken): their ends anchor where the vehicle was,
    so the last point is placed on the route piece being flown, not on the nearest of several
    close, parallel passes. The last point is then placed within ``tol_m`` (the straight or arc it
    was spraying), or ``loose_m`` where the vehicle cut a corner there. A stop within ``step_m``
    of the end of its spraying stretch is that end: the mission's own switch-off, which the
    sampling (the track's spacing) and a pump lead flown slowly (the vehicle crawls along the
    short leg it makes, so the pump goes off up to that lead early) keep the last point short of.

    Raises ValueError when a run does not lie on the route (another mission's track).
    """
    pts = np.asarray(runs, dtype=float).reshape(-1, 2)
    if not len(pts):
        return SprayStop(0.0, 0.0, math.nan, math.nan, 0.0, False)
    segs = [r.segment for r in route.segments]
    anchors = distances_along(segs, pts[:-1], loose_m) if len(pts) > 1 else np.zeros(0)
    # the last run's start: its anchor may lie up to loose_m past the true place
    from_m = max(0.0, float(anchors[-1]) - loose_m) if len(anchors) else 0.0
    last = pts[-1:]
    try:
        d = float(distances_along(segs, last, tol_m, from_m)[0])
    except ValueError:
        d = float(distances_along(segs, last, loose_m, from_m)[0])
    off = _off_route(route, d, pts[-1])
    end = _spray_stretch_end(route, d)
    snapped = 1e-9 < end - d <= step_m
    if snapped:
        d = end
    return SprayStop(sprayed_before(route, d), d, float(pts[-1, 0]), float(pts[-1, 1]), off, snapped)


def _off_route(route: Route, d: float, p: np.ndarray) -> float:
    q = points_along([r.segment for r in route.segments], np.array([d]))[0]
    return float(np.hypot(*(q - p)))


def _spray_stretch_end(route: Route, d: float) -> float:
    """The route distance where the spraying stretch at ``d`` (consecutive spraying pieces) ends
    (``d`` itself when the piece there is dry)."""
    start, end, on = 0.0, d, False
    for r in route.segments:
        stop = start + r.segment.length_m
        if on and not r.spraying:
            break
        if stop >= d - 1e-9:
            if not r.spraying:
                break
            on, end = True, stop
        start = stop
    return end
