"""Resuming an interrupted sortie where its spray stopped (pure: no I/O).

The resumed sortie is built like any sortie of the split (``SortieBuilder.build_span``): entered
on the pass's line with the same run-in, spraying from the breakpoint to the end of the work it
finishes, and back to the refill point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from .planner import Problem
from .route import Route
from .sorties import Application, Sortie, SortieBuilder, SortieLimits, refill_point

__all__ = ["Resumed", "resume_after"]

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
