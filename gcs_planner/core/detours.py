"""The paper's improved detour: r_z arcs tangent to the pass and to the zone, hugging the zone.

Everything here is in a pass's local frame: s along travel, t to the left, the pass on t = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .obstacles import hugged_circle
from .segments import Arc, Segment, area_between_path_and_axis, path_length

__all__ = ["Detour", "improved_detour", "closed_form_extra_length", "closed_form_area"]


@dataclass(frozen=True, slots=True)
class Detour:
    """One obstacle passed on one side: its segments and the paper's two measures."""

    side: int  # +1 left of travel, -1 right
    s_from_m: float  # where the detour leaves the pass line
    s_to_m: float  # where it rejoins it
    segments: tuple[Segment, ...]
    extra_length_m: float  # Eq. (1) term, closed form
    area_m2: float  # S of this detour, closed form
    excursion_m: float  # farthest lateral distance from the pass line
    relation: str  # "opposite" (centre on the other side), "same", or "centred"

    @property
    def geometric_extra_length_m(self) -> float:
        """Length of the constructed segments minus the straight line they replace."""
        return path_length(self.segments) - (self.s_to_m - self.s_from_m)

    @property
    def geometric_area_m2(self) -> float:
        """Area between the constructed segments and the pass line, by Green's theorem."""
        return area_between_path_and_axis(self.segments)


def _theta(h: float, rho: float, turn_radius_m: float) -> float:
    ratio = h / (rho + turn_radius_m)
    return math.acos(max(-1.0, min(1.0, ratio)))


def closed_form_extra_length(h: float, rho: float, turn_radius_m: float) -> float:
    """Eq. (1) per obstacle: dL = 2 [ (r + r_z) theta - sqrt((r + r_z)^2 - h^2) ], theta = acos(h / (r + r_z)).

    ``h`` is r_z + l for an opposite-side detour and r_z - l for a same-side one (signed form:
    h = r_z - t', with t' the hugged circle's centre offset towards the detour side).
    """
    big = rho + turn_radius_m
    return 2.0 * (big * _theta(h, rho, turn_radius_m) - math.sqrt(max(0.0, big * big - h * h)))


def closed_form_area(h: float, rho: float, turn_radius_m: float) -> float:
    """S per obstacle: area between the detour and the pass line (m^2).

    With theta as in Eq. (1), d = (r + r_z) sin(theta) and t' = r_z - h:
    S = (r^2 - r_z^2) theta + r t' sin(theta) + r_z^2 sin(theta) + d r_z (1 - cos(theta)).
    For an opposite-side detour this equals r_z^2 (tan(theta) - theta) + r^2 theta - l^2 d / h.
    """
    rz = turn_radius_m
    th = _theta(h, rho, rz)
    d = (rho + rz) * math.sin(th)
    t_c = rz - h
    return (
        (rho * rho - rz * rz) * th + rho * t_c * math.sin(th) + rz * rz * math.sin(th) + d * rz * (1.0 - math.cos(th))
    )


def improved_detour(s_m: float, t_m: float, radius_m: float, side: int, turn_radius_m: float) -> Detour:
    """The improved detour around a zone centred at (``s_m``, ``t_m``) to ``side`` (+1 left, -1 right).

    Leave the pass on an r_z arc tangent to the pass and externally tangent to the hugged circle
    (the zone, or its small-obstacle model), follow that circle over its extreme point, and come
    back symmetrically.
    """
    if not 0.0 <= abs(t_m) < radius_m:
        raise ValueError(f"zone does not cross the pass: |t_m|={abs(t_m)!r} >= radius_m={radius_m!r}")
    rz = turn_radius_m
    t_c, rho = hugged_circle(t_m, radius_m, side, rz)
    tc_side = side * t_c  # centre offset towards the detour side
    h = rz - tc_side
    th = _theta(h, rho, rz)
    d = (rho + rz) * math.sin(th)
    # Built for a left detour, then mirrored (t -> -t) for a right one.
    pieces_left = (
        Arc((s_m - d, rz), rz, -math.pi / 2, th),
        Arc((s_m, tc_side), rho, math.pi / 2 + th, -2.0 * th),
        Arc((s_m + d, rz), rz, -math.pi / 2 - th, th),
    )
    segments = tuple(pieces_left if side == 1 else (_mirror(a) for a in pieces_left))
    if abs(t_m) < 1e-12:
        relation = "centred"
    else:
        relation = "opposite" if side * t_m < 0 else "same"
    return Detour(
        side=side,
        s_from_m=s_m - d,
        s_to_m=s_m + d,
        segments=segments,
        extra_length_m=closed_form_extra_length(h, rho, rz),
        area_m2=closed_form_area(h, rho, rz),
        excursion_m=tc_side + rho,
        relation=relation,
    )


def _mirror(arc: Arc) -> Arc:
    return Arc((arc.center[0], -arc.center[1]), arc.radius_m, -arc.start_angle_rad, -arc.sweep_rad)
