"""Rest-to-rest, jerk-limited motion along one mission leg, as ArduCopter's waypoint navigation plans it.

ArduCopter (AC_WPNav, 4.x) moves its position target along each leg with an S-curve that starts
and ends at rest: jerk rises and falls in raised-cosine ramps (their length set by the snap the
airframe allows), acceleration is capped by WPNAV_ACCEL and speed by WPNAV_SPEED. Corners are
not flown by one curve: the next leg's S-curve starts while this one is still braking and the two
are *added* (see ``flight``). This module is the one-leg part: a profile along a path length,
and the leg's geometry (a straight line or a circular arc) that turns a distance into a point.
The S-curve itself is ``core.pace``'s, which the planner uses to time whole missions.
"""

from __future__ import annotations

import math
from array import array
from bisect import bisect_right
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ...core.pace import PaceLimits, Phase, accel_state, jerk_ramp_s, profiles

__all__ = ["Leg", "Limits", "SCurve", "jerk_ramp_s"]

_GRID = 400  # samples of the acceleration phase; the cruise and the braking are exact


def _sampled(ph: Phase) -> tuple[array[float], array[float], array[float], array[float]]:
    """Time, acceleration, speed and distance of a one-leg phase on a fine grid (``core.pace``'s
    closed form, tabulated once: the model looks it up 100 times a second), as arrays of doubles
    (read as Python floats, 8 bytes a value in the profiles' cache)."""
    t = np.linspace(0.0, float(ph.duration_s[0]), _GRID)
    s, v, a = accel_state(ph, t)
    return array("d", t.tolist()), array("d", a.tolist()), array("d", v.tolist()), array("d", s.tolist())


@dataclass(frozen=True, slots=True)
class SCurve:
    """Distance, speed and acceleration along a leg of ``length_m`` against time, from rest to rest.

    The peak speed is ``speed_m_s`` when the leg is long enough to reach it, else the highest speed
    from which it can still brake within the leg. ``accel_end_s``/``decel_start_s`` bound the cruise.
    """

    length_m: float
    speed_limit_m_s: float
    peak_m_s: float
    accel_end_s: float
    decel_start_s: float
    end_s: float
    _t: array[float]
    _a: array[float]
    _v: array[float]
    _s: array[float]

    @staticmethod
    @lru_cache(maxsize=4096)
    def plan(length_m: float, speed_m_s: float, accel_m_s2: float, jerk_m_s3: float, ramp_s: float) -> SCurve:
        """The profile for a leg (cached: densified arcs repeat the same leg many times)."""
        if not (length_m > 0 and speed_m_s > 0 and accel_m_s2 > 0 and jerk_m_s3 > 0 and ramp_s > 0):
            raise ValueError(
                f"SCurve needs positive length, speed, accel, jerk and ramp, got "
                f"{length_m!r}, {speed_m_s!r}, {accel_m_s2!r}, {jerk_m_s3!r}, {ramp_s!r}"
            )

        limits = PaceLimits(1.0, accel_m_s2, jerk_m_s3=jerk_m_s3)
        prof = profiles(np.array([length_m]), np.array([speed_m_s]), limits, ramp_s)
        acc_s, end_s = float(prof.phase.duration_s[0]), float(prof.end_s[0])
        t, a, v, s = _sampled(prof.phase)
        return SCurve(length_m, speed_m_s, float(prof.phase.peak[0]), acc_s, end_s - acc_s, end_s, t, a, v, s)

    def at(self, t_s: float) -> tuple[float, float, float]:
        """(distance m, speed m/s, acceleration m/s^2) along the leg at ``t_s`` after its start."""
        t = min(max(t_s, 0.0), self.end_s)
        if t <= self.accel_end_s:
            return self._table(t)
        if t <= self.decel_start_s:
            return self._s[-1] + self.peak_m_s * (t - self.accel_end_s), self.peak_m_s, 0.0
        s, v, a = self._table(self.end_s - t)
        return self.length_m - s, v, -a

    def _table(self, x: float) -> tuple[float, float, float]:
        """Distance, speed and acceleration of the acceleration phase at ``x`` s, interpolated on
        its grid as ``np.interp`` does (the same operations, to the bit), without numpy's cost per
        call: the model asks 10^5 times a flight."""
        t, s, v, a = self._t, self._s, self._v, self._a
        if x != x:  # NaN in, NaN out, as np.interp
            return x, x, x
        j = bisect_right(t, x) - 1
        if j < 0:
            return s[0], v[0], a[0]
        if j >= len(t) - 1 or t[j] == x:
            return s[j], v[j], a[j]
        dx, w = t[j + 1] - t[j], x - t[j]
        return (
            (s[j + 1] - s[j]) / dx * w + s[j],
            (v[j + 1] - v[j]) / dx * w + v[j],
            (a[j + 1] - a[j]) / dx * w + a[j],
        )


@dataclass(frozen=True, slots=True)
class Limits:
    """What a leg's S-curve obeys: WPNAV_SPEED (or the last DO_CHANGE_SPEED), WPNAV_ACCEL, the corner
    acceleration, WPNAV_JERK and the jerk ramp (``jerk_ramp_s``)."""

    speed_m_s: float
    accel_m_s2: float
    corner_accel_m_s2: float
    jerk_m_s3: float
    ramp_s: float

    def plan(self, length_m: float, speed_m_s: float | None = None) -> SCurve:
        speed = self.speed_m_s if speed_m_s is None else speed_m_s
        return SCurve.plan(round(length_m, 6), speed, self.accel_m_s2, self.jerk_m_s3, self.ramp_s)


@dataclass
class Leg:
    """One leg being flown: its geometry, its S-curve and the time since it started.

    ``center``/``sweep_rad`` make it a circular arc (``center`` relative to ``origin``, the sweep
    counter-clockwise positive); without them it is straight to ``origin + delta``.
    """

    origin: tuple[float, float]
    delta: tuple[float, float]
    profile: SCurve
    center: tuple[float, float] | None = None
    sweep_rad: float = 0.0
    t_s: float = 0.0

    @property
    def radius_m(self) -> float:
        return math.inf if self.center is None else math.hypot(*self.center)

    @property
    def remaining_s(self) -> float:
        return self.profile.end_s - self.t_s

    @property
    def started(self) -> bool:
        return self.t_s > 0.0

    @property
    def finished(self) -> bool:
        return self.t_s >= self.profile.end_s

    def advance(self, dt_s: float) -> None:
        self.t_s = min(self.t_s + dt_s, self.profile.end_s)

    def state(self, t_s: float | None = None) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """Offset from the origin, velocity and acceleration (x, y pairs) at ``t_s`` (default: now)."""
        s, v, a = self.profile.at(self.t_s if t_s is None else t_s)
        if self.center is None:
            ux, uy = self.delta[0] / self.profile.length_m, self.delta[1] / self.profile.length_m
            return (ux * s, uy * s), (ux * v, uy * v), (ux * a, uy * a)
        cx, cy = self.center
        r, sign = self.radius_m, math.copysign(1.0, self.sweep_rad)
        ang = math.atan2(-cy, -cx) + sign * s / r
        rx, ry = math.cos(ang), math.sin(ang)
        tx, ty = sign * -ry, sign * rx
        return (cx + r * rx, cy + r * ry), (tx * v, ty * v), (tx * a - rx * v * v / r, ty * a - ry * v * v / r)

    @classmethod
    def straight(cls, start: tuple[float, float], end: tuple[float, float], limits: Limits) -> Leg | None:
        d = (end[0] - start[0], end[1] - start[1])
        length = math.hypot(*d)
        if length < 1e-6:
            return None
        return cls(start, d, limits.plan(length))

    @classmethod
    def arc(cls, start: tuple[float, float], end: tuple[float, float], sweep_rad: float, limits: Limits) -> Leg | None:
        """An arc from ``start`` to ``end`` turning ``sweep_rad`` (CCW +), flown no faster than
        sqrt(corner accel * R); straight when the sweep is under a degree, as ArduCopter does."""
        chord = math.hypot(end[0] - start[0], end[1] - start[1])
        if abs(sweep_rad) < math.radians(1.0) or chord < 1e-6:
            return cls.straight(start, end, limits)
        r = chord / (2.0 * abs(math.sin(sweep_rad / 2.0)))
        h = math.sqrt(max(0.0, r * r - chord * chord / 4.0)) * (1.0 if abs(sweep_rad) <= math.pi else -1.0)
        ux, uy = (end[0] - start[0]) / chord, (end[1] - start[1]) / chord
        s = 1.0 if sweep_rad > 0 else -1.0  # the centre lies left of the chord for a counter-clockwise arc
        center = (chord / 2.0 * ux - s * h * uy, chord / 2.0 * uy + s * h * ux)
        speed = min(limits.speed_m_s, math.sqrt(limits.corner_accel_m_s2 * r))
        d = (end[0] - start[0], end[1] - start[1])
        return cls(start, d, limits.plan(r * abs(sweep_rad), speed), center, sweep_rad)
