"""Turning strategies (the paper's Section 3.3): the pass order and how each turn is flown.

Every turn is the shortest Dubins path from one pass's end to the next pass's start at a radius
and speed the strategy chooses. Between adjacent passes 2 r_p apart this gives the paper's turns:
arc, straight 2 r_p - 2 r_z, arc when r_p > r_z; a semicircle when r_p = r_z; and, when
r_p < r_z, a bulb (omega) turn at r_z, or a semicircle of radius r_p at reduced speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .dubins import dubins_shortest
from .modes import Turning
from .segments import Segment
from .vehicle import VehicleLimits

__all__ = ["STRATEGIES", "TurnPlan", "line_order", "turn_speed_radius", "turn_segments", "skip_step"]

STRATEGIES = (Turning.PAPER, Turning.SLOW_DOWN, Turning.BULB)
# Tighter than this, a semicircle's waypoint polygon has too few legs (at 0.3 m spacing) for its
# curvature to survive degE7 rounding, and no spray drone turns so sharply.
MIN_SLOW_TURN_RADIUS_M = 1.0


@dataclass(frozen=True, slots=True)
class TurnPlan:
    """The order the swath lines are flown in, and which turns are allowed to slow down."""

    order: tuple[int, ...]
    slow_turns: frozenset[int]  # index i: the turn after the i-th line of ``order`` may slow down


def skip_step(spray_radius_m: float, turn_radius_m: float) -> int:
    """Lines skipped per turn so a cruise-speed U-turn fits: the smallest k with 2 k r_p >= 2 r_z."""
    return max(1, math.ceil(turn_radius_m / spray_radius_m - 1e-9))


def line_order(strategy: str, lines: int, spray_radius_m: float, turn_radius_m: float) -> TurnPlan:
    """The paper's orders.

    - ``bulb``: adjacent lines, every turn at cruise speed (a bulb turn where 2 r_p < 2 r_z);
    - ``slow-down``: adjacent lines, slowing for every turn too tight at cruise speed;
    - ``paper``: adjacent when r_p >= r_z; otherwise the skip-row order of Fig. 8: lines
      1, 1 + k, 1 + 2k, ... outwards, then the next residue class back, and so on (k = 2 in the
      paper: 1, 3, 5, ... then the even lines), with one slow turn between classes.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
    every = frozenset(range(lines - 1))
    if strategy == "bulb":
        return TurnPlan(tuple(range(lines)), frozenset())
    if strategy == "slow-down":
        return TurnPlan(tuple(range(lines)), every)
    k = skip_step(spray_radius_m, turn_radius_m)
    if k == 1 or lines <= 1:
        return TurnPlan(tuple(range(lines)), frozenset())
    order: list[int] = []
    slow: set[int] = set()
    ascending = True
    for c in range(min(k, lines)):
        members = list(range(c, lines, k))
        if not ascending:
            members.reverse()
        if order:
            slow.add(len(order) - 1)  # the class change: the only turn between close lines
        order += members
        ascending = not ascending
    return TurnPlan(tuple(order), frozenset(slow))


def turn_speed_radius(limits: VehicleLimits, lateral_gap_m: float, may_slow: bool) -> tuple[float, float]:
    """(speed, radius) for a turn between lines ``lateral_gap_m`` apart.

    At cruise speed unless ``may_slow`` and a U-turn at r_z does not fit (gap < 2 r_z): then a
    semicircle of radius gap / 2 at v' = sqrt(a_lat gap / 2), unless v' is below the vehicle's
    minimum speed or the semicircle is tighter than ``MIN_SLOW_TURN_RADIUS_M`` (lines that close
    are turned between at cruise speed, as a bulb).
    """
    rz = limits.turn_radius_m
    if may_slow and 1e-9 < lateral_gap_m < 2.0 * rz - 1e-9:
        radius = lateral_gap_m / 2.0
        speed = limits.speed_for_radius(radius)
        if speed >= limits.min_speed_m_s - 1e-12 and radius >= MIN_SLOW_TURN_RADIUS_M:
            return speed, radius
    return limits.speed_m_s, rz


def turn_segments(
    end_pose: tuple[float, float, float], start_pose: tuple[float, float, float], radius_m: float
) -> list[Segment]:
    """The shortest curvature-bounded connection (Dubins) from one pose to the next."""
    return dubins_shortest(end_pose, start_pose, radius_m).segments()
