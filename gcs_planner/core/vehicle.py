"""Vehicle limits that travel through every stage: speed, turn radius, accelerations."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["VehicleLimits"]


@dataclass(frozen=True, slots=True)
class VehicleLimits:
    """Cruise speed and the limits that set the turn radius at any speed and the cost of speed changes.

    The turn radius at speed v is v^2 / max_lateral_accel, but never below ``turn_radius_m`` at
    cruise speed (the paper's r_z): ``max_lateral_accel_m_s2`` defaults to v^2 / r_z.
    """

    speed_m_s: float
    turn_radius_m: float
    max_lateral_accel_m_s2: float
    max_accel_m_s2: float = 2.0
    min_speed_m_s: float = 1.0  # no commanded speed below this (DO_CHANGE_SPEED); capped at cruise

    def __post_init__(self) -> None:
        for name in ("speed_m_s", "turn_radius_m", "max_lateral_accel_m_s2", "max_accel_m_s2", "min_speed_m_s"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")

    @classmethod
    def from_cruise(
        cls,
        speed_m_s: float,
        min_turn_radius_m: float,
        max_lateral_accel_m_s2: float | None = None,
        max_accel_m_s2: float = 2.0,
        min_speed_m_s: float = 1.0,
    ) -> VehicleLimits:
        """Limits from the mission's speed, r_z and optional lateral acceleration."""
        a_lat = speed_m_s**2 / min_turn_radius_m if max_lateral_accel_m_s2 is None else max_lateral_accel_m_s2
        radius = max(min_turn_radius_m, speed_m_s**2 / a_lat)
        return cls(speed_m_s, radius, a_lat, max_accel_m_s2, min(min_speed_m_s, speed_m_s))

    def radius_at(self, speed_m_s: float) -> float:
        """Tightest turn radius at ``speed_m_s`` (m)."""
        return speed_m_s**2 / self.max_lateral_accel_m_s2

    def speed_for_radius(self, radius_m: float) -> float:
        """Fastest speed that can fly a turn of ``radius_m`` (capped at cruise): v' = v sqrt(r / r_z)."""
        return min(self.speed_m_s, math.sqrt(radius_m * self.max_lateral_accel_m_s2))

    def speed_change_loss_s(self, v1_m_s: float, v2_m_s: float) -> float:
        """Time lost by one speed change at ``max_accel`` versus an instant change (s).

        The change happens on the faster side: covering d = (vf^2 - vs^2) / 2a takes (vf - vs) / a
        instead of d / vf, a loss of (vf - vs)^2 / (2 a vf).
        """
        vf, vs = max(v1_m_s, v2_m_s), min(v1_m_s, v2_m_s)
        return 0.0 if vf <= 0 else (vf - vs) ** 2 / (2.0 * self.max_accel_m_s2 * vf)
