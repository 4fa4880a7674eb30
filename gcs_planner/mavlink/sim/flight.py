"""A copter flying a mission the way ArduCopter's AUTO mode does: S-curve legs blended at corners.

ArduCopter (AC_WPNav, 4.x) plans every leg as its own rest-to-rest S-curve (``scurve``). When the
next waypoint is known ("fast waypoint"), it starts the next leg's S-curve while this leg is still
braking and adds the two, so the position target leaves this leg before the corner and joins the
next leg after it: the corner is rounded towards its inside. The next leg starts once this leg is
braking, will finish before the next one has accelerated, and the blended turn's midpoint stays
within WPNAV_RADIUS of the corner, below both legs' speeds and within the corner acceleration. The
waypoint counts as reached half way through that blend. Legs too short to reach the commanded
speed are flown slower, as on the real vehicle (about 0.5 m/s on a 2 m arc densified at 0.1 m).
The vehicle chases that target with a lag, which cuts a few centimetres further inside.

It also carries a spray tank and a battery: the tank empties at the planned flow while the pump is
on (rate x swath x ground speed / 10,000 L/s, as ``core.sorties.Application``), the battery drains
with the time in the air, and either running out turns it home (RTL) with a warning STATUSTEXT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core.pace import Pace, PaceLimits, pace
from ...geo import LocalFrame
from ...mission.items import Cmd, MissionItem
from .scurve import Leg, Limits, jerk_ramp_s

__all__ = ["FlightModel", "TrackPoint", "NAV_COMMANDS", "pump_switch", "fly_mission", "mission_pace", "RTL_MODE"]

NAV_COMMANDS = frozenset(
    {Cmd.NAV_TAKEOFF, Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT, Cmd.NAV_LAND, Cmd.NAV_RETURN_TO_LAUNCH}
)
_STEP_S = 0.01  # the model's own time step (ArduCopter runs its waypoint controller at 100-400 Hz)
RTL_MODE = 6  # ArduCopter's custom mode number of RTL


def pump_switch(it: MissionItem, on_pwm: int) -> bool | None:
    """What a pump item commands (True on, False off), or None for any other item.

    DO_SPRAYER param1 (ArduPilot), DO_SET_SERVO to the pump's on PWM, DO_SET_RELAY param2, and PX4's
    DO_SET_ACTUATOR (the pump's actuator at +1; the others NaN).
    """
    c = it.command
    if c == Cmd.DO_SPRAYER:
        return it.param1 > 0
    if c == Cmd.DO_SET_SERVO:
        return int(it.param2) == on_pwm
    if c == Cmd.DO_SET_RELAY:
        return it.param2 > 0
    if c == Cmd.DO_SET_ACTUATOR:
        return any(p > 0 for p in (it.param1, it.param2, it.param3, it.param4) if not math.isnan(p))
    return None


@dataclass(frozen=True, slots=True)
class TrackPoint:
    t_s: float
    x_m: float
    y_m: float
    alt_m: float
    speed_m_s: float  # ground speed, climb included
    spraying: bool


@dataclass
class FlightModel:
    """Flies NAV_TAKEOFF, NAV_WAYPOINT, NAV_ARC_WAYPOINT, RTL and LAND; obeys DO_CHANGE_SPEED and the
    spray commands. ``speed_m_s`` is the commanded horizontal speed (WPNAV_SPEED, then
    DO_CHANGE_SPEED); the ``wp_*`` fields are ArduCopter's WPNAV_* defaults (4.x). The corner
    acceleration (WPNAV_ACCEL_C, 0 = twice WPNAV_ACCEL) never exceeds ``max_lateral_accel_m_s2``,
    which also caps the speed on an arc at sqrt(a * R).
    """

    frame: LocalFrame
    speed_m_s: float
    max_lateral_accel_m_s2: float
    wp_accel_m_s2: float = 2.5  # WPNAV_ACCEL 250 cm/s^2
    wp_accel_c_m_s2: float = 0.0  # WPNAV_ACCEL_C: 0 = 2 x WPNAV_ACCEL
    wp_jerk_m_s3: float = 1.0  # WPNAV_JERK
    wp_radius_m: float = 2.0  # WPNAV_RADIUS 200 cm
    # The vehicle chases its position target: velocity = target's + pos_gain x position error
    # (PSC_POSXY_P), acceleration = target's + vel_gain x velocity error (PSC_VELXY_P), reached with a
    # first-order lag of response_s (attitude and motors). 0.4 s reproduces ArduCopter SITL's flown
    # clearance on the paper mission within 1 cm; 0 puts the vehicle on its target.
    response_s: float = 0.4
    pos_gain: float = 1.0
    vel_gain: float = 2.0
    climb_m_s: float = 2.0
    spray_on_pwm: int = 1900
    pump_latency_s: float = 0.0  # spray reaches the ground this long after the command
    # Tank and battery (None: unlimited). Flow while spraying: litres_per_m x ground speed (the
    # ArduPilot sprayer scales its pump with ground speed), or x the commanded speed for a plain
    # servo or relay pump (flow_with_speed False).
    litres_per_m: float = 0.0
    flow_with_speed: bool = True
    tank_l: float | None = None
    battery_s: float | None = None
    tank_left_l: float = 0.0
    battery_left_s: float = 0.0
    sprayed_l: float = 0.0  # every litre sprayed since the model was made (all sorties)
    rtl_reason: str | None = None  # why it left the mission for home (None: it did not)
    texts: list[str] = field(default_factory=list)  # STATUSTEXT warnings not yet sent
    rtl_alt_m: float = 15.0  # RTL_ALT 1500 cm
    x: float = 0.0
    y: float = 0.0
    alt: float = 0.0
    heading: float = math.pi / 2
    ground_speed_m_s: float = 0.0
    t: float = 0.0
    spraying: bool = False
    armed: bool = False
    running: bool = False
    landed: bool = True
    current: int = 0
    reached: list[int] = field(default_factory=list)
    reached_s: list[float] = field(default_factory=list)  # when each of ``reached`` was (model time)
    track: list[TrackPoint] = field(default_factory=list)
    items: list[MissionItem] = field(default_factory=list)
    _warned: set[str] = field(default_factory=set)
    _pump: list[tuple[float, bool]] = field(default_factory=list)  # commanded switches not yet effective
    _prev: Leg | None = None  # the leg before, still braking into the corner
    _this: Leg | None = None
    _next: Leg | None = None  # the leg after the corner, once known (a "fast" waypoint)
    _next_index: int | None = None  # its item
    _descending: bool = False  # over the RTL/LAND point
    _h: float = _STEP_S  # the step being flown
    _vel: tuple[float, float] = (0.0, 0.0)  # the vehicle's, horizontal
    _acc: tuple[float, float] = (0.0, 0.0)

    @property
    def corner_accel_m_s2(self) -> float:
        a = self.wp_accel_c_m_s2 if self.wp_accel_c_m_s2 > 0 else 2.0 * self.wp_accel_m_s2
        return min(a, self.max_lateral_accel_m_s2)

    def __post_init__(self) -> None:
        self.refill()

    @property
    def pace_limits(self) -> PaceLimits:
        """The model's waypoint-navigation limits, for ``core.pace``."""
        return PaceLimits(
            self.max_lateral_accel_m_s2,
            self.wp_accel_m_s2,
            self.wp_accel_c_m_s2,
            self.wp_jerk_m_s3,
            self.wp_radius_m,
            self.climb_m_s,
        )

    def refill(self) -> None:
        """A full tank and a fresh battery (the ground crew, between sorties)."""
        self.tank_left_l = self.tank_l if self.tank_l is not None else 0.0
        self.battery_left_s = self.battery_s if self.battery_s is not None else 0.0

    def load(self, items: list[MissionItem], first: int) -> None:
        self.items, self.current = items, first
        self.reached.clear()
        self.reached_s.clear()
        self._prev = self._this = self._next = None
        self._next_index = None
        self._vel, self._acc = (0.0, 0.0), (0.0, 0.0)
        self.rtl_reason = None
        self._descending = False
        self._warned.clear()

    def return_to_launch(self, reason: str) -> None:
        """Leave the mission for home (RTL): pump off, climb to ``rtl_alt_m``, straight back, land,
        disarm. On the mission's own way home (its last RTL or LAND) only the warning is sent."""
        if self.rtl_reason is not None or not self.running or self.landed:
            return
        if self._homeward():
            if reason not in self._warned:
                self._warned.add(reason)
                self.texts.append(f"{reason} on the way home")
            return
        self.rtl_reason = reason
        self.texts.append(f"{reason}: RTL")
        self._pump.append((self.t + self.pump_latency_s, False))
        self._prev = self._this = self._next = None
        self._next_index = None
        self._descending = False

    def _local(self, it: MissionItem) -> tuple[float, float]:
        x, y = self.frame.to_local(np.array([[it.lat_deg, it.lon_deg]]))[0]
        return float(x), float(y)

    def step(self, dt: float) -> None:
        """Advance the model by ``dt`` seconds of simulated time."""
        x0, y0, alt0 = self.x, self.y, self.alt
        left = dt
        while left > 1e-12:
            h = min(_STEP_S, left)
            left -= h
            self.t += h
            while self._pump and self._pump[0][0] <= self.t:
                self.spraying = self._pump.pop(0)[1]
            if self.running:
                self._h = h
                xa, ya = self.x, self.y
                self._fly(h)
                self._use(h, math.hypot(self.x - xa, self.y - ya))
        if dt > 0:
            moved = math.hypot(self.x - x0, self.y - y0)
            self.ground_speed_m_s = math.hypot(moved, self.alt - alt0) / dt
            if moved > 1e-9:
                self.heading = math.atan2(self.y - y0, self.x - x0)
        self.track.append(TrackPoint(self.t, self.x, self.y, self.alt, self.ground_speed_m_s, self.spraying))

    def _homeward(self) -> bool:
        """Flying the mission's last item, an RTL or a LAND."""
        last = self.current >= len(self.items) - 1
        return last and bool(self.items) and self.items[-1].command in (Cmd.NAV_RETURN_TO_LAUNCH, Cmd.NAV_LAND)

    def _use(self, h: float, moved_m: float) -> None:
        """Spray from the tank and drain the battery over one step; RTL when either runs out."""
        if self.spraying and self.litres_per_m > 0:
            litres = self.litres_per_m * (moved_m if self.flow_with_speed else self.speed_m_s * h)
            if self.tank_l is not None:
                litres = min(litres, self.tank_left_l)
                self.tank_left_l -= litres
            self.sprayed_l += litres
            if self.tank_l is not None and self.tank_left_l <= 1e-9:
                self.spraying = False  # the pump runs dry
                self.return_to_launch("tank empty")
        if self.battery_s is not None and not self.landed:
            self.battery_left_s -= h
            if self.battery_left_s <= 0:
                self.return_to_launch("battery empty")

    # -- the mission sequence -------------------------------------------------------------------
    def _nav_after(self, index: int) -> int | None:
        """The next navigation item after ``index`` (DO commands in between are skipped)."""
        for k in range(index + 1, len(self.items)):
            if self.items[k].command in NAV_COMMANDS:
                return k
        return None

    def _complete(self) -> None:
        """The current navigation item is done: run the DO commands after it, move to the next."""
        self.reached.append(self.current)
        self.reached_s.append(self.t)
        self.current += 1
        while self.current < len(self.items) and self.items[self.current].command not in NAV_COMMANDS:
            self._do(self.items[self.current])
            self.reached.append(self.current)
            self.reached_s.append(self.t)
            self.current += 1
        if self.current >= len(self.items):
            self.running = False

    def _do(self, it: MissionItem) -> None:
        if it.command == Cmd.DO_CHANGE_SPEED and it.param2 > 0:
            self.speed_m_s = it.param2  # for the legs planned from now on
            return
        on = pump_switch(it, self.spray_on_pwm)
        if on is not None:
            self._pump.append((self.t + self.pump_latency_s, on))

    def _fly(self, h: float) -> None:
        if self.rtl_reason is not None:
            if self._this is None and not self._descending and self.alt < self.rtl_alt_m - 1e-6:
                self._vertical(self.rtl_alt_m, h)  # ArduCopter climbs to RTL_ALT before it turns home
            elif self._descend_at((0.0, 0.0), h):
                self.running = False
            return
        if self.current < len(self.items) and self.items[self.current].command not in NAV_COMMANDS:
            self._do(self.items[self.current])  # DO commands before the first navigation item
            self.reached.append(self.current)
            self.reached_s.append(self.t)
            self.current += 1
            return
        if self.current >= len(self.items):
            self.running = False
            return
        it = self.items[self.current]
        c = it.command
        if c == Cmd.NAV_TAKEOFF:
            self.landed = False
            if self._vertical(it.z, h):
                self._complete()
        elif c in (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT):
            if self._this is None:
                self._this = self._leg_to(self.current, (self.x, self.y))
                self._plan_next()
            if self._this is None or self._advance(h):
                self._corner_passed()
        else:  # RTL, LAND: to the point, stop, descend
            if c == Cmd.NAV_RETURN_TO_LAUNCH:
                target = (0.0, 0.0)
            else:  # a LAND without a position lands where the vehicle is
                target = (self.x, self.y) if it.x == 0 and it.y == 0 else self._local(it)
            if self._descend_at(target, h):
                self._complete()

    def _descend_at(self, target: tuple[float, float], h: float) -> bool:
        """Fly to ``target`` (once), stop, descend and disarm; True once landed."""
        if self._this is None and not self._descending:
            self._this = self._leg_to(self.current, (self.x, self.y), target, straight=True)
            self._descending = self._this is None
        if not self._descending and self._advance(h):
            self._this, self._descending = None, True
        if self._descending and self._vertical(0.0, h):
            self.landed, self.armed, self.spraying, self._descending = True, False, False, False
            return True
        return False

    def _vertical(self, target_alt: float, h: float) -> bool:
        step = self.climb_m_s * h
        new = min(target_alt, self.alt + step) if target_alt >= self.alt else max(target_alt, self.alt - step)
        self.alt = new
        return abs(self.alt - target_alt) < 1e-6

    # -- legs -----------------------------------------------------------------------------------
    def _leg_to(
        self, index: int, start: tuple[float, float], end: tuple[float, float] | None = None, straight: bool = False
    ) -> Leg | None:
        it = self.items[min(index, len(self.items) - 1)]
        end = end if end is not None else self._local(it)
        limits = Limits(
            self.speed_m_s,
            self.wp_accel_m_s2,
            self.corner_accel_m_s2,
            self.wp_jerk_m_s3,
            jerk_ramp_s(self.wp_jerk_m_s3),
        )
        if it.command == Cmd.NAV_ARC_WAYPOINT and not straight:
            sweep = -math.radians(it.param1)  # MAVLink: positive clockwise
            return Leg.arc(start, end, sweep, limits)
        return Leg.straight(start, end, limits)

    def _plan_next(self) -> None:
        """Know the leg after this one when ArduCopter would: no hold time here, a waypoint next."""
        self._next, self._next_index = None, None
        it = self.items[self.current]
        k = self._nav_after(self.current)
        if self._this is None or it.param1 > 0 or k is None:
            return
        if self.items[k].command not in (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT):
            return
        end = self._this.origin[0] + self._this.delta[0], self._this.origin[1] + self._this.delta[1]
        self._next, self._next_index = self._leg_to(k, end), k

    def _advance(self, h: float) -> bool:
        """Move the target ``h`` seconds along; True once the corner (or the leg's end) is passed."""
        this, prev, nxt = self._this, self._prev, self._next
        assert this is not None
        if prev is not None:
            prev.advance(h)
        this.advance(h)
        done = this.finished
        if nxt is not None and not nxt.started:
            if this.t_s >= this.profile.decel_start_s and this.remaining_s <= nxt.profile.accel_end_s:
                if self._may_turn(this, nxt):
                    nxt.advance(h)
        elif nxt is not None:
            nxt.advance(h)
            done = done or nxt.t_s >= this.remaining_s
        self._place()
        return done

    def _may_turn(self, this: Leg, nxt: Leg) -> bool:
        """The blended turn's midpoint: near the corner, slower than both legs, within the corner
        acceleration (ArduCopter's conditions for starting the next leg early)."""
        half = this.remaining_s / 2.0
        p1, v1, a1 = this.state(this.t_s + half)
        p2, v2, a2 = nxt.state(half)
        mid = p1[0] - this.delta[0] + p2[0], p1[1] - this.delta[1] + p2[1]
        speed = math.hypot(v1[0] + v2[0], v1[1] + v2[1])
        return (
            math.hypot(*mid) < self.wp_radius_m
            and speed < min(this.profile.speed_limit_m_s, nxt.profile.speed_limit_m_s)
            and math.hypot(a1[0] + a2[0], a1[1] + a2[1]) < self.corner_accel_m_s2
        )

    def _corner_passed(self) -> None:
        """This waypoint is reached: the next leg (already under way, or from rest) becomes this one."""
        old = self._this
        k = self._next_index
        self._complete()
        if not self.running or self.items[self.current].command not in (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT):
            self._prev = self._this = self._next = None
            return
        if k == self.current and self._next is not None:
            self._prev, self._this = old, self._next
        else:
            self._prev, self._this = None, None
            self._this = self._leg_to(self.current, (self.x, self.y))
        self._plan_next()

    def _place(self) -> None:
        """Move the vehicle after its target: this leg's origin plus every active leg's offset."""
        this = self._this
        assert this is not None
        (px, py), (vx, vy), (ax, ay) = this.state()
        px, py = px + this.origin[0], py + this.origin[1]
        if self._prev is not None and not self._prev.finished:
            p, v, a = self._prev.state()
            px, py = px + p[0] - self._prev.delta[0], py + p[1] - self._prev.delta[1]
            vx, vy, ax, ay = vx + v[0], vy + v[1], ax + a[0], ay + a[1]
        if self._next is not None and self._next.started:
            p, v, a = self._next.state()
            px, py, vx, vy, ax, ay = px + p[0], py + p[1], vx + v[0], vy + v[1], ax + a[0], ay + a[1]
        if self.response_s <= 0:
            self.x, self.y = px, py
            return
        # the vehicle follows its target through a position and a velocity loop (floats, not
        # 2-vectors: this runs 10^5 times a flight)
        h, (mx, my), (wvx, wvy), (wax, way) = self._h, (self.x, self.y), self._vel, self._acc
        gain, k = self.vel_gain, min(1.0, h / self.response_s)
        want_x = ax + gain * (vx + self.pos_gain * (px - mx) - wvx)
        want_y = ay + gain * (vy + self.pos_gain * (py - my) - wvy)
        self._acc = wax + (want_x - wax) * k, way + (want_y - way) * k
        self._vel = wvx + self._acc[0] * h, wvy + self._acc[1] * h
        self.x, self.y = mx + self._vel[0] * h, my + self._vel[1] * h


def fly_mission(
    model: FlightModel, items: list[MissionItem], first: int, *, limit_s: float = 20_000.0, dt_s: float = 0.1
) -> None:
    """Arm ``model`` and fly ``items`` from ``first`` to the end (or a failsafe landing, or
    ``limit_s`` of simulated time) with no clock or socket: a track point every ``dt_s``."""
    model.load(items, first)
    model.armed = model.running = True
    end = model.t + limit_s
    while model.running and model.t < end:
        model.step(dt_s)


def mission_pace(model: FlightModel, items: list[MissionItem], first: int) -> Pace:
    """The pace ``model`` flies ``items`` from ``first`` at, by ``core.pace`` (no time stepping):
    take-off climb, the waypoint legs (speeds as the model plans them, corners blended where it
    would), the final RTL or LAND leg from rest and the descent. An arc item counts as its chord."""
    speed, alt = model.speed_m_s, 0.0
    pts: list[tuple[float, float]] = [(model.x, model.y)]
    cmd: list[float] = []
    holds: list[bool] = []
    final: tuple[float, float] | None = None
    for it in items[first:]:
        c = it.command
        if c == Cmd.DO_CHANGE_SPEED and it.param2 > 0:
            speed = it.param2
        elif c == Cmd.NAV_TAKEOFF:
            alt = it.z
        elif c in (Cmd.NAV_WAYPOINT, Cmd.NAV_ARC_WAYPOINT):
            pts.append(model._local(it))
            cmd.append(speed)
            holds.append(it.param1 > 0)
        elif c in (Cmd.NAV_RETURN_TO_LAUNCH, Cmd.NAV_LAND):
            land_here = c == Cmd.NAV_LAND and it.x == 0 and it.y == 0
            final = (0.0, 0.0) if c == Cmd.NAV_RETURN_TO_LAUNCH else (pts[-1] if land_here else model._local(it))
            break
    chained = ~np.array(holds[:-1], dtype=bool) if len(holds) > 1 else np.zeros(0, dtype=bool)
    speeds = np.array(cmd)
    if final is not None:  # from rest, at the speed in force once the last waypoint is reached
        pts.append(final)
        speeds = np.append(speeds, speed)
        chained = np.append(chained, False) if len(cmd) else chained
    limits = model.pace_limits
    return pace(np.array(pts), speeds, chained, limits, 2.0 * alt / limits.climb_m_s)
