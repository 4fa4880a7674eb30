"""A kinematic copter flying a mission: speed, lateral-acceleration limit, acceptance radius, spray."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...geo import LocalFrame
from ...mission.items import Cmd, MissionItem

__all__ = ["FlightModel", "TrackPoint"]


@dataclass(frozen=True, slots=True)
class TrackPoint:
    t_s: float
    x_m: float
    y_m: float
    alt_m: float
    speed_m_s: float
    spraying: bool


@dataclass
class FlightModel:
    """Flies NAV_TAKEOFF, NAV_WAYPOINT, NAV_ARC_WAYPOINT, RTL and LAND; obeys DO_CHANGE_SPEED and the
    spray commands. Headings turn at most a_lat / v per second, so turns are flown at
    radius >= v^2 / a_lat; a waypoint counts as reached within ``acceptance_m``.
    """

    frame: LocalFrame
    speed_m_s: float
    max_lateral_accel_m_s2: float
    acceptance_m: float = 0.3
    climb_m_s: float = 2.0
    spray_on_pwm: int = 1900
    pump_latency_s: float = 0.0  # spray reaches the ground this long after the command
    x: float = 0.0
    y: float = 0.0
    alt: float = 0.0
    heading: float = math.pi / 2
    t: float = 0.0
    spraying: bool = False
    armed: bool = False
    running: bool = False
    landed: bool = True
    current: int = 0
    reached: list[int] = field(default_factory=list)
    track: list[TrackPoint] = field(default_factory=list)
    items: list[MissionItem] = field(default_factory=list)
    _leg_from: tuple[float, float] | None = None  # where the current leg started
    _pump: list[tuple[float, bool]] = field(default_factory=list)  # commanded switches not yet effective
    _arc: list[float] | None = None  # centre x, y, radius, start angle, sweep, angle flown so far

    def load(self, items: list[MissionItem], first: int) -> None:
        self.items, self.current = items, first
        self.reached.clear()

    def _local(self, it: MissionItem) -> tuple[float, float]:
        x, y = self.frame.to_local(np.array([[it.lat_deg, it.lon_deg]]))[0]
        return float(x), float(y)

    def step(self, dt: float) -> None:
        """Advance the model by ``dt`` seconds of simulated time."""
        self.t += dt
        while self._pump and self._pump[0][0] <= self.t:
            self.spraying = self._pump.pop(0)[1]
        if self.running and self.current < len(self.items):
            self._fly(self.items[self.current], dt)
        self.track.append(
            TrackPoint(self.t, self.x, self.y, self.alt, self.speed_m_s if self.running else 0.0, self.spraying)
        )

    def _next(self) -> None:
        self.reached.append(self.current)
        self.current += 1
        self._arc = None
        if self.current >= len(self.items):
            self.running = False

    def _fly(self, it: MissionItem, dt: float) -> None:
        c = it.command
        if c == Cmd.DO_CHANGE_SPEED:
            if it.param2 > 0:
                self.speed_m_s = it.param2
            return self._next()
        if c in (Cmd.DO_SPRAYER, Cmd.DO_SET_SERVO, Cmd.DO_SET_RELAY):
            on = (
                it.param1 > 0
                if c == Cmd.DO_SPRAYER
                else (int(it.param2) == self.spray_on_pwm if c == Cmd.DO_SET_SERVO else it.param2 > 0)
            )
            self._pump.append((self.t + self.pump_latency_s, on))
            return self._next()
        if c == Cmd.NAV_TAKEOFF:
            self.landed = False
            self.alt = min(it.z, self.alt + self.climb_m_s * dt)
            if self.alt >= it.z - 1e-6:
                self._next()
            return None
        if c in (Cmd.NAV_RETURN_TO_LAUNCH, Cmd.NAV_LAND):
            target = (0.0, 0.0) if c == Cmd.NAV_RETURN_TO_LAUNCH else self._local(it)
            if self._move_to(target, dt):
                self.alt = max(0.0, self.alt - self.climb_m_s * dt)
                if self.alt <= 0.0:
                    self.landed, self.armed, self.spraying = True, False, False
                    self._next()
            return None
        if c == Cmd.NAV_ARC_WAYPOINT:
            return self._fly_arc(it, dt)
        if c == Cmd.NAV_WAYPOINT:
            if self._move_to(self._local(it), dt):
                self._next()
            return None
        return self._next()  # anything else: done at once

    def _move_to(self, target: tuple[float, float], dt: float) -> bool:
        """Steer towards ``target``; True once it is reached or passed (as an autopilot accepts an
        intermediate waypoint when it crosses the line through it, square to the leg)."""
        dx, dy = target[0] - self.x, target[1] - self.y
        dist = math.hypot(dx, dy)
        step = self.speed_m_s * dt
        if self._leg_from is None:
            self._leg_from = (self.x, self.y)
        lx, ly = target[0] - self._leg_from[0], target[1] - self._leg_from[1]
        passed = (lx * -dx + ly * -dy) >= 0.0 and math.hypot(lx, ly) > 1e-9
        if dist <= max(self.acceptance_m, step) or passed:
            if dist <= step:
                self.x, self.y = target
            self._leg_from = target
            return True
        want = math.atan2(dy, dx)
        turn = math.remainder(want - self.heading, 2 * math.pi)
        max_turn = self.max_lateral_accel_m_s2 / max(self.speed_m_s, 1e-6) * dt
        self.heading += max(-max_turn, min(max_turn, turn))
        self.x += step * math.cos(self.heading)
        self.y += step * math.sin(self.heading)
        return False

    def _fly_arc(self, it: MissionItem, dt: float) -> None:
        end = self._local(it)
        if self._arc is None:
            sweep = -math.radians(it.param1)  # MAVLink: positive clockwise
            chord = math.hypot(end[0] - self.x, end[1] - self.y)
            if abs(sweep) < 1e-9 or chord < 1e-9:
                self._next()
                return
            r = chord / (2 * abs(math.sin(sweep / 2)))
            mid = math.atan2(end[1] - self.y, end[0] - self.x)
            # the centre lies to the left of the chord for a counter-clockwise arc
            h = math.sqrt(max(0.0, r * r - chord * chord / 4)) * (1 if abs(sweep) <= math.pi else -1)
            s = 1 if sweep > 0 else -1
            mx, my = (self.x + end[0]) / 2, (self.y + end[1]) / 2
            cx, cy = mx - s * h * math.sin(mid), my + s * h * math.cos(mid)
            self._arc = [cx, cy, r, math.atan2(self.y - cy, self.x - cx), sweep, 0.0]
        cx, cy, r, a0, sweep, done = self._arc
        new = min(abs(sweep), done + self.speed_m_s * dt / r)
        self._arc[5] = new
        a = a0 + math.copysign(new, sweep)
        self.x, self.y = cx + r * math.cos(a), cy + r * math.sin(a)
        self.heading = a + math.copysign(math.pi / 2, sweep)
        if new >= abs(sweep) - 1e-9:
            self.x, self.y = end
            self._next()
