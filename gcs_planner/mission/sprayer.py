"""ArduPilot's sprayer parameters (AC_Sprayer) that give the planned litres per hectare.

AC_Sprayer (libraries/AC_Sprayer/AC_Sprayer.cpp) drives the pump servo, while DO_SPRAYER has it
running and the ground speed is at least SPRAY_SPEED_MIN (cm/s), at
``min(max(speed_cm_s * SPRAY_PUMP_RATE, 100 * SPRAY_PUMP_MIN), 10000)`` of its 0-10000 range:
SPRAY_PUMP_RATE is the pump's percentage at 1 m/s, so the flow follows the speed and the dose
per hectare holds at any speed above the minimum. With a pump whose flow at 100 % is
``pump_max_l_min`` and grows in proportion to its output, the rate ``R`` L/ha over a swath ``w``
m needs ``R * w * v / 10000`` L/s at ``v`` m/s, so

    SPRAY_PUMP_RATE = 100 * (R * w * 60 / 10000) / pump_max_l_min   (% per m/s)

independent of speed. The pump saturates above ``100 / SPRAY_PUMP_RATE`` m/s (under-dose): the
fastest spraying speed must stay below it. SPRAY_PUMP_MIN over-doses below ``PUMP_MIN /
PUMP_RATE`` m/s, so SPRAY_SPEED_MIN is never set below that speed; otherwise it is half the
slowest planned spraying speed (the aircraft slows at waypoint corners, and AC_Sprayer stops
the pump after 1 s under the minimum). SPRAY_SPINNER is set only when the file gives a PWM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["SprayerParams", "sprayer_params", "MAV_PARAM_INT8", "MAV_PARAM_INT16", "MAV_PARAM_REAL32"]

MAV_PARAM_INT8, MAV_PARAM_INT16, MAV_PARAM_REAL32 = 2, 4, 9  # MAV_PARAM_TYPE, as AC_Sprayer declares them
_SPEED_MIN_MAX_CM_S = 1000.0  # SPRAY_SPEED_MIN's @Range


@dataclass(frozen=True, slots=True)
class SprayerParams:
    """The AC_Sprayer values, and the figures they come from.

    ``pump_pct_at_speed``: the pump output at the cruise spraying speed; ``flow_l_min``: the flow
    then; ``problems``: why the rate cannot be held (the pump saturates, or its minimum
    over-doses at the slowest spraying speed), empty when it can.
    """

    pump_rate_pct: float  # SPRAY_PUMP_RATE, % at 1 m/s
    speed_min_cm_s: float  # SPRAY_SPEED_MIN
    pump_min_pct: int  # SPRAY_PUMP_MIN
    spinner_pwm: int | None  # SPRAY_SPINNER (None: left as the vehicle has it)
    pump_pct_at_speed: float
    flow_l_min: float
    speed_m_s: float
    problems: tuple[str, ...] = ()

    def values(self) -> list[tuple[str, float, int]]:
        """(name, value, MAV_PARAM_TYPE) in the order to set them: SPRAY_ENABLE first (ArduPilot
        hides the other SPRAY_* parameters while it is 0)."""
        out = [
            ("SPRAY_ENABLE", 1.0, MAV_PARAM_INT8),
            ("SPRAY_PUMP_RATE", round(self.pump_rate_pct, 3), MAV_PARAM_REAL32),
            ("SPRAY_SPEED_MIN", self.speed_min_cm_s, MAV_PARAM_REAL32),
            ("SPRAY_PUMP_MIN", float(self.pump_min_pct), MAV_PARAM_INT8),
        ]
        if self.spinner_pwm is not None:
            out.append(("SPRAY_SPINNER", float(self.spinner_pwm), MAV_PARAM_INT16))
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "params": {name: value for name, value, _ in self.values()},
            "pump_pct_at_speed": self.pump_pct_at_speed,
            "flow_l_min": self.flow_l_min,
            "speed_m_s": self.speed_m_s,
            "problems": list(self.problems),
        }


def sprayer_params(
    rate_l_ha: float,
    swath_m: float,
    pump_max_l_min: float,
    spray_speeds_m_s: tuple[float, float, float],
    pump_min_pct: int = 0,
    spinner_pwm: int | None = None,
) -> SprayerParams:
    """The AC_Sprayer values giving ``rate_l_ha`` over ``swath_m`` with a pump of ``pump_max_l_min``.

    Parameters
    ----------
    spray_speeds_m_s : (slowest, cruise, fastest) planned ground speed while spraying, m/s.
    pump_min_pct : the pump's lowest output while spraying, % (SPRAY_PUMP_MIN).
    spinner_pwm : SPRAY_SPINNER, us; None leaves it alone.

    >>> p = sprayer_params(10.0, 5.0, 5.0, (3.0, 5.0, 5.0))
    >>> round(p.pump_rate_pct, 3), p.speed_min_cm_s, round(p.flow_l_min, 2)
    (6.0, 150.0, 1.5)
    """
    for name, v in (("rate_l_ha", rate_l_ha), ("swath_m", swath_m), ("pump_max_l_min", pump_max_l_min)):
        if not v > 0:
            raise ValueError(f"{name} must be > 0, got {v!r}")
    slow, cruise, fast = spray_speeds_m_s
    if not 0 < slow <= cruise <= fast:
        raise ValueError(f"spray_speeds_m_s must be 0 < slowest <= cruise <= fastest, got {spray_speeds_m_s!r}")
    per_m_s_l_min = rate_l_ha * swath_m * 60.0 / 10_000.0  # flow at 1 m/s
    pump_rate = 100.0 * per_m_s_l_min / pump_max_l_min
    problems = []
    if pump_rate * fast > 100.0 + 1e-9:
        problems.append(
            f"the pump saturates: {rate_l_ha:g} L/ha at {fast:g} m/s needs {per_m_s_l_min * fast:.2f} L/min, "
            f"the pump gives {pump_max_l_min:g} L/min at 100 % (fly slower than {100.0 / pump_rate:.2f} m/s, "
            "or use a larger pump)"
        )
    floor_cm_s = 100.0 * pump_min_pct / pump_rate  # below it SPRAY_PUMP_MIN over-doses
    speed_min = float(max(math.floor(50.0 * slow), math.ceil(floor_cm_s)))
    if speed_min > 100.0 * slow:
        problems.append(
            f"SPRAY_PUMP_MIN {pump_min_pct} % over-doses below {floor_cm_s / 100.0:.2f} m/s, and the route sprays "
            f"at {slow:g} m/s (lower pump_min_pct, or plan faster turns)"
        )
    if speed_min > _SPEED_MIN_MAX_CM_S:
        speed_min = _SPEED_MIN_MAX_CM_S
    return SprayerParams(
        pump_rate_pct=pump_rate,
        speed_min_cm_s=float(speed_min),
        pump_min_pct=pump_min_pct,
        spinner_pwm=spinner_pwm,
        pump_pct_at_speed=min(100.0, pump_rate * cruise),
        flow_l_min=min(pump_max_l_min, per_m_s_l_min * cruise),
        speed_m_s=cruise,
        problems=tuple(problems),
    )
