"""The pace a copter flies a mission at: ArduCopter's S-curve legs blended at corners (pure, numpy).

ArduCopter (AC_WPNav, 4.x; and the simulator's flight model, ``mavlink.sim.flight``) plans every
leg as a rest-to-rest jerk-limited S-curve and starts the next leg while this one is braking
when the blended corner stays within WPNAV_RADIUS, below both legs' speeds and within the corner
acceleration. Short legs (a densified arc) never reach the commanded speed, so a turn takes far
longer than its length over the cruise speed. This module computes, for every leg at once,
when it starts, when its waypoint is reached and how far the position target has gone at any
time: closed-form S-curves (raised-cosine jerk ramps) and a vectorised search of each corner's
blend, no time stepping. The simulator uses the same S-curve (``accel_state``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .legs import Pieces, command_cuts, cut_table, legs_of, route_legs, states_at, straight_through_next

if TYPE_CHECKING:
    from .route import RouteSegment

__all__ = [
    "PaceLimits",
    "Pace",
    "jerk_ramp_s",
    "accel_phase",
    "accel_state",
    "profiles",
    "pace",
    "planned_speeds",
    "route_legs",
    "straight_through_next",
    "route_pace",
    "flown_time_s",
    "pump_commands",
]

_STEP_S = 0.01  # the flight model's time step: a corner blends on this grid
_SNAP_M = 0.05  # a pump command this close to where the spray switches goes there
_GRID = 48  # corner blend candidates tried per corner when the earliest one fails


def jerk_ramp_s(jerk_m_s3: float, input_tc_s: float = 0.15, accel_max_rad_s2: float = 19.2) -> float:
    """Duration of a jerk ramp (0 to full jerk) from the airframe's snap limit.

    ArduCopter derives snap from the attitude controller: jerk * pi / (2 * input time constant),
    at most the roll/pitch angular acceleration times g, then halved. Defaults: ATC_INPUT_TC 0.15 s,
    ATC_ACCEL_R_MAX 110000 cdeg/s^2; with WPNAV_JERK 1 m/s^3 the ramp takes 0.30 s.
    """
    snap = min(jerk_m_s3 * math.pi / (2.0 * max(input_tc_s, 0.1)), accel_max_rad_s2 * 9.80665) * 0.5
    return jerk_m_s3 * math.pi / (2.0 * snap)


@dataclass(frozen=True, slots=True)
class PaceLimits:
    """ArduCopter's waypoint-navigation limits (WPNAV_* defaults, 4.x) and how the converter
    densifies arcs (``chord_tol_m``, ``min_spacing_m``), which set the legs' lengths."""

    max_lateral_accel_m_s2: float
    accel_m_s2: float = 2.5  # WPNAV_ACCEL
    accel_c_m_s2: float = 0.0  # WPNAV_ACCEL_C: 0 = 2 x WPNAV_ACCEL
    jerk_m_s3: float = 1.0  # WPNAV_JERK
    wp_radius_m: float = 2.0  # WPNAV_RADIUS
    climb_m_s: float = 2.0  # take-off climb and landing descent
    altitude_m: float = 0.0  # climbed after take-off and descended before landing
    chord_tol_m: float = 0.1
    min_spacing_m: float = 0.3

    def __post_init__(self) -> None:
        for name in ("max_lateral_accel_m_s2", "accel_m_s2", "jerk_m_s3", "wp_radius_m", "climb_m_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")

    @property
    def corner_accel_m_s2(self) -> float:
        a = self.accel_c_m_s2 if self.accel_c_m_s2 > 0 else 2.0 * self.accel_m_s2
        return min(a, self.max_lateral_accel_m_s2)

    @property
    def ramp_s(self) -> float:
        return jerk_ramp_s(self.jerk_m_s3)

    @property
    def vertical_s(self) -> float:
        """Take-off climb and landing descent."""
        return 2.0 * self.altitude_m / self.climb_m_s


@dataclass(frozen=True, slots=True)
class Phase:
    """Acceleration phases from rest to ``peak`` (arrays): a raised-cosine jerk pulse up, a held
    acceleration, the same pulse down; symmetric in time, so the mean speed is half the peak."""

    peak: np.ndarray
    accel: np.ndarray  # held between the pulses
    jerk: np.ndarray  # the pulses' height
    ramp_s: float  # each flank of a pulse
    top_s: np.ndarray  # a pulse's flat top
    hold_s: np.ndarray

    @property
    def pulse_s(self) -> np.ndarray:
        return np.asarray(2.0 * self.ramp_s + self.top_s)

    @property
    def duration_s(self) -> np.ndarray:
        out: np.ndarray = 2.0 * self.pulse_s + self.hold_s
        return out

    @property
    def distance_m(self) -> np.ndarray:
        out: np.ndarray = 0.5 * self.peak * self.duration_s
        return out

    def take(self, idx: np.ndarray) -> Phase:
        return Phase(self.peak[idx], self.accel[idx], self.jerk[idx], self.ramp_s, self.top_s[idx], self.hold_s[idx])


def accel_phase(peak_m_s: np.ndarray, accel_m_s2: float, jerk_m_s3: float, ramp_s: float) -> Phase:
    """The acceleration phase to each ``peak_m_s`` from rest (ArduCopter's S-curve segments)."""
    v = np.maximum(np.asarray(peak_m_s, dtype=float), 1e-9)
    tj, jm = ramp_s, jerk_m_s3
    a = np.where(v <= 2.0 * jm * tj * tj, v / (2.0 * tj), 0.5 * jm * (np.sqrt(tj * tj + 4.0 * v / jm) - tj))
    a = np.minimum(a, accel_m_s2)
    low = a <= jm * tj
    j = np.where(low, a / tj, jm)
    top = np.where(low, 0.0, a / jm - tj)
    hold = np.maximum(0.0, v / a - (2.0 * tj + top))
    return Phase(v, a, j, tj, top, hold)


def accel_state(ph: Phase, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance, speed and acceleration ``t_s`` into each phase (closed form, clipped to the phase)."""
    total = ph.duration_s
    t = np.clip(np.asarray(t_s, dtype=float), 0.0, total)
    second = t > 0.5 * total
    u = np.where(second, total - t, t)  # the second half mirrors the first
    tj, w, jm = ph.ramp_s, math.pi / ph.ramp_s, ph.jerk
    # rise
    r = np.minimum(u, tj)
    a = 0.5 * jm * (r - np.sin(w * r) / w)
    v = 0.5 * jm * (r * r / 2.0 - (1.0 - np.cos(w * r)) / (w * w))
    s = 0.5 * jm * (r**3 / 6.0 - (r - np.sin(w * r) / w) / (w * w))
    # flat top of the jerk pulse
    q = np.clip(u - tj, 0.0, ph.top_s)
    s, v, a = s + v * q + a * q * q / 2.0 + jm * q**3 / 6.0, v + a * q + jm * q * q / 2.0, a + jm * q
    # fall
    f = np.clip(u - tj - ph.top_s, 0.0, tj)
    s = s + v * f + a * f * f / 2.0 + 0.5 * jm * (f**3 / 6.0 + (f - np.sin(w * f) / w) / (w * w))
    v = v + a * f + 0.5 * jm * (f * f / 2.0 + (1.0 - np.cos(w * f)) / (w * w))
    a = a + 0.5 * jm * (f + np.sin(w * f) / w)
    # held acceleration
    h = np.maximum(u - ph.pulse_s, 0.0)
    s, v, a = s + v * h + a * h * h / 2.0, v + a * h, np.where(h > 0, ph.accel, a)
    s = np.where(second, ph.distance_m - ph.peak * u + s, s)
    v = np.where(second, ph.peak - v, v)
    return s, v, a


@dataclass(frozen=True, slots=True)
class Profiles:
    """Rest-to-rest S-curves of legs of ``length_m`` (arrays): accelerate, cruise at the peak, brake."""

    length_m: np.ndarray
    speed_limit_m_s: np.ndarray
    phase: Phase

    @property
    def end_s(self) -> np.ndarray:
        p = self.phase
        cruise = np.maximum(0.0, self.length_m - 2.0 * p.distance_m) / p.peak
        out: np.ndarray = 2.0 * p.duration_s + cruise
        return out

    def state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distance, speed and acceleration along each leg ``t_s`` after its start."""
        end, acc_s = self.end_s, self.phase.duration_s
        t = np.clip(t_s, 0.0, end)
        braking = t > end - acc_s
        cruising = (t > acc_s) & ~braking
        s, v, a = accel_state(self.phase, np.where(braking, end - t, np.minimum(t, acc_s)))
        s = np.where(braking, self.length_m - s, np.where(cruising, s + self.phase.peak * (t - acc_s), s))
        return s, v, np.where(braking, -a, np.where(cruising, 0.0, a))


# (leg length, speed) -> the peak a short leg reaches; one dict for one set of limits and ramp
Peaks = dict[tuple[float, float], float]


def profiles(
    length_m: np.ndarray,
    speed_m_s: np.ndarray,
    limits: PaceLimits,
    ramp_s: float | None = None,
    known: Peaks | None = None,
) -> Profiles:
    """Each leg's S-curve: the commanded speed where the leg is long enough to reach it, else the
    highest speed it can still brake from within the leg (``ramp_s``: default the limits' own).

    ``known``: the peaks of short legs found before with the same limits and ramp, filled with
    the new ones (each pair's bisection is its own: the same peak, to the bit, in any company).
    """
    length = np.maximum(np.asarray(length_m, dtype=float), 1e-9)
    speed = np.asarray(speed_m_s, dtype=float)
    acc, jerk = limits.accel_m_s2, limits.jerk_m_s3
    ramp = limits.ramp_s if ramp_s is None else ramp_s
    peak = speed.copy()
    short = np.flatnonzero(2.0 * accel_phase(speed, acc, jerk, ramp).distance_m > length)
    if len(short):
        # each distinct (length, speed) bisected once: the legs of every arc of a radius are alike
        first, back = _distinct(length[short], speed[short])
        want, top = length[short][first], speed[short][first]
        keys = list(zip(want.tolist(), top.tolist()))
        found = np.array([known.get(k, math.nan) for k in keys]) if known else np.full(len(keys), math.nan)
        todo = np.flatnonzero(np.isnan(found))
        lo, hi = np.zeros(len(todo)), top[todo]
        for _ in range(40 if len(todo) else 0):
            mid = 0.5 * (lo + hi)
            ok = 2.0 * accel_phase(mid, acc, jerk, ramp).distance_m <= want[todo]
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        found[todo] = np.maximum(lo, 1e-6)
        if known is not None:
            known.update(zip([keys[i] for i in todo.tolist()], found[todo].tolist()))
        peak[short] = found[back]
    return Profiles(length, speed, accel_phase(peak, acc, jerk, ramp))


def _distinct(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each distinct pair (a[i], b[i]) first comes in sorted order, and which of those each
    pair is: ``first[back]`` picks every pair's equal (np.unique's, without loading numpy.ma)."""
    order = np.lexsort((b, a))
    sa, sb = a[order], b[order]
    new = np.ones(len(order), dtype=bool)
    new[1:] = (sa[1:] != sa[:-1]) | (sb[1:] != sb[:-1])
    back = np.empty(len(order), dtype=np.int64)
    back[order] = np.cumsum(new) - 1
    return order[new], back


@dataclass(frozen=True, slots=True)
class Pace:
    """When each leg starts, ends and reaches its waypoint, and the target's progress in time.

    Times are seconds after the first leg starts; ``vertical_s`` (take-off and landing) comes on top
    in ``flight_time_s``."""

    start_s: np.ndarray  # each leg's S-curve starts
    end_s: np.ndarray  # and ends
    reached_s: np.ndarray  # its waypoint counts as reached (the mission moves on, DO items run)
    length_m: np.ndarray
    profiles: Profiles
    vertical_s: float

    @property
    def legs_s(self) -> float:
        return float(self.end_s.max()) if len(self.end_s) else 0.0

    @property
    def flight_time_s(self) -> float:
        return self.legs_s + self.vertical_s

    def distance_at(self, t_s: np.ndarray) -> np.ndarray:
        """Metres along the legs the position target has gone at ``t_s`` (the legs being flown at once
        add up: at most two overlap)."""
        t = np.asarray(t_s, dtype=float)
        n = len(self.start_s)
        if n == 0:
            return np.zeros_like(t)
        cum = np.concatenate(([0.0], np.cumsum(self.length_m)))
        k = np.clip(np.searchsorted(self.start_s, t, side="right") - 1, 0, n - 1)
        out = cum[k] + self._along(k, t)
        prev = np.maximum(k - 1, 0)
        both: np.ndarray = np.where(k > 0, out - self.length_m[prev] + self._along(prev, t), out)
        return both

    def _along(self, k: np.ndarray, t: np.ndarray) -> np.ndarray:
        p = self.profiles
        sub = Profiles(p.length_m[k], p.speed_limit_m_s[k], p.phase.take(k))
        return sub.state(t - self.start_s[k])[0]


def pace(
    points: np.ndarray,
    speed_m_s: np.ndarray,
    chained: np.ndarray,
    limits: PaceLimits,
    vertical_s: float = 0.0,
    known: Peaks | None = None,
) -> Pace:
    """The pace of legs from ``points[0]`` through ``points[1:]``.

    ``speed_m_s`` (N): the speed commanded for each leg (the last DO_CHANGE_SPEED before its
    waypoint); ``chained`` (N - 1): leg k + 1 is known while leg k is flown (no hold time, a
    waypoint next), so the corner may blend, and leg k + 1 is planned then, at the speed in force
    for leg k. A leg under a micrometre takes no time and breaks the chain on both sides, as in
    ArduCopter (no leg to fly: the next one is planned from rest once it is reached).
    ``known``: short legs' peaks found before (``profiles``).
    """
    pts = np.asarray(points, dtype=float)
    d = np.diff(pts, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    n = len(length)
    real = length > 1e-6
    chained = np.asarray(chained, dtype=bool) & real[:-1] & real[1:]
    prof = profiles(length, planned_speeds(speed_m_s, chained), limits, known=known)
    end = np.where(real, prof.end_s, 0.0)
    unit = d / np.maximum(length, 1e-12)[:, None]
    blend = np.zeros(max(n - 1, 0))  # how long before leg k's end leg k + 1 starts (0: from rest)
    if n > 1:
        blend = _blends(prof, unit, chained, limits)
    offset = np.concatenate((end[:-1] - blend, [end[-1]])) if n else end
    start = np.concatenate(([0.0], np.cumsum(offset)[:-1])) if n else end
    reached = start + end - np.concatenate((blend / 2.0, [0.0])) if n else end
    return Pace(start, start + end, reached, length, prof, vertical_s)


def _blends(prof: Profiles, unit: np.ndarray, chained: np.ndarray, limits: PaceLimits) -> np.ndarray:
    """For each corner, the remaining time of leg k when leg k + 1 starts: the largest u on the
    model's step grid, at most leg k's braking and leg k + 1's acceleration, whose blended
    midpoint is within WPNAV_RADIUS, slower than both legs and within the corner acceleration."""
    acc_s = prof.phase.duration_s
    u_max = np.where(chained, np.minimum(acc_s[:-1], acc_s[1:]), 0.0)
    out = np.zeros(len(u_max))
    todo = np.flatnonzero(u_max > 0)
    ok = _may_turn(prof, unit, todo, u_max[todo], limits)
    out[todo[ok]] = u_max[todo[ok]]
    rest = todo[~ok]
    if len(rest):
        frac = 1.0 - np.arange(1, _GRID + 1) / _GRID
        u = (u_max[rest][:, None] * frac[None, :]).ravel()
        u = np.maximum(u, _STEP_S)
        idx = np.repeat(rest, _GRID)
        good = _may_turn(prof, unit, idx, u, limits).reshape(len(rest), _GRID)
        first = np.argmax(good, axis=1)
        hit = good[np.arange(len(rest)), first]
        out[rest[hit]] = u.reshape(len(rest), _GRID)[np.flatnonzero(hit), first[hit]]
    return out


def _may_turn(prof: Profiles, unit: np.ndarray, k: np.ndarray, u: np.ndarray, limits: PaceLimits) -> np.ndarray:
    """ArduCopter's test for starting leg k + 1 with ``u`` seconds of leg k left (see ``flight``)."""
    half = u / 2.0
    ph = prof.phase
    r1, v1, a1 = accel_state(ph.take(k), half)  # leg k braking: mirrored acceleration
    s2, v2, a2 = accel_state(ph.take(k + 1), half)
    d1, d2 = unit[k], unit[k + 1]
    mid = -r1[:, None] * d1 + s2[:, None] * d2
    vel = v1[:, None] * d1 + v2[:, None] * d2
    acc = -a1[:, None] * d1 + a2[:, None] * d2
    cap = np.minimum(prof.speed_limit_m_s[k], prof.speed_limit_m_s[k + 1])
    ok: np.ndarray = (
        (np.hypot(mid[:, 0], mid[:, 1]) < limits.wp_radius_m)
        & (np.hypot(vel[:, 0], vel[:, 1]) < cap)
        & (np.hypot(acc[:, 0], acc[:, 1]) < limits.corner_accel_m_s2)
    )
    return ok


def planned_speeds(commanded_m_s: np.ndarray, chained: np.ndarray) -> np.ndarray:
    """The speed each leg is flown at: a leg planned ahead (chained to the one before) takes the speed
    commanded for the leg before it; DO_CHANGE_SPEED runs only once that leg's waypoint is reached."""
    out = np.asarray(commanded_m_s, dtype=float).copy()
    if len(out) > 1:
        out[1:] = np.where(chained, out[:-1], out[1:])
    return out


def route_pace(
    segments: list[RouteSegment] | Pieces,
    limits: PaceLimits,
    known: Peaks | None = None,
    pump: Sequence[bool] | None = None,
) -> tuple[Pace, np.ndarray]:
    """The pace of a route's pieces (or their table) as the converter's mission flies them
    (take-off and landing included in ``flight_time_s``), and the index of the piece each leg
    ends in (``known``: short legs' peaks found before, ``profiles``; ``pump``: the pieces' pump
    commands where they are not their own)."""
    table = segments if isinstance(segments, Pieces) else Pieces(segments)
    pts, cmd, owner = legs_of(table, limits, None if pump is None else np.asarray(pump, dtype=bool))
    chained = np.ones(max(len(cmd) - 1, 0), dtype=bool)
    return pace(pts, cmd, chained, limits, limits.vertical_s, known), owner


def flown_time_s(segments: Sequence[RouteSegment], limits: PaceLimits) -> float:
    """Take-off to landing of a route's pieces at the pace the vehicle flies them."""
    return route_pace(list(segments), limits)[0].flight_time_s


def _route_at_legs(pace_: Pace, owner: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knots mapping metres along the legs to route distance: every piece's end, where both agree."""
    leg_cum = np.concatenate(([0.0], np.cumsum(pace_.length_m)))
    last = np.flatnonzero(np.append(owner[1:] != owner[:-1], True))  # each piece's last leg
    return np.concatenate(([0.0], leg_cum[last + 1])), np.concatenate(([0.0], starts[owner[last] + 1]))


def pump_commands(
    pieces: list[RouteSegment],
    runs: list[tuple[float, float]],
    latency_s: float,
    limits: PaceLimits,
    rounds: int = 4,
) -> list[tuple[float, bool]]:
    """Where to command the pump (sorted (route distance, on)) so that the spray, ``latency_s`` after
    each command, starts and stops at the ends of ``runs`` (route distances), at the pace the
    vehicle flies there: each command is a waypoint whose DO item runs when it is reached.

    The command points change the legs (each is a waypoint), so the pace is taken again with them,
    and each moved by what its spray still misses, ``rounds`` times; each keeps the placement
    whose spray missed least.
    """
    switches = sorted([(a, True) for a, _ in runs] + [(b, False) for _, b in runs])
    if latency_s <= 0.0 or not switches:
        return switches
    want = np.array([d for d, _ in switches])
    low = np.concatenate(([0.0], want[:-1]))  # a command never goes before the switch before it
    extra = [d for d, _ in switches]
    table = Pieces(pieces)  # each round's cut pieces: these but for the few a command cuts
    starts = np.concatenate(([0.0], np.cumsum(table.length_m)))
    total = float(starts[-1])
    known: Peaks = {}  # every round's legs are mostly the legs of the round before
    p, owner = route_pace(table, limits, known)
    if not len(owner):
        return switches  # pieces of a nanometre or less: no leg to fly, nothing to lead by
    legs, route = _route_at_legs(p, owner, starts)
    grid = _times(p)
    t_want = np.interp(np.interp(want, route, legs), p.distance_at(grid), grid)
    at = np.interp(p.distance_at(t_want - latency_s), legs, route)
    at = np.clip(at, low, want)
    arcs = ~table.line

    def on_arc(d: np.ndarray) -> np.ndarray:
        """Commands on an arc closer than the waypoint spacing go to the switch itself: a corner
        that tight would fail the turn check, and at the speed flown there it costs centimetres."""
        k = np.clip(np.searchsorted(starts, d, side="right") - 1, 0, len(pieces) - 1)
        return arcs[k] if len(pieces) else np.zeros(len(d), dtype=bool)

    at = np.where(want - at < np.where(on_arc(at), limits.min_spacing_m, _SNAP_M), want, at)
    best, best_miss = at.copy(), np.full(len(at), np.inf)
    tried: list[np.ndarray] = []
    for _ in range(rounds):
        if any(np.array_equal(at, before) for before in tried):
            break  # a placement tried before: the rounds from here repeat what they gave then
        tried.append(at)
        commands = [(float(d), on) for d, (_, on) in zip(at, switches)]
        cut = cut_table(table, pieces, command_cuts(total, commands, extra))
        states = states_at(cut.length_m, commands)
        cut_starts = np.concatenate(([0.0], np.cumsum(cut.length_m)))
        p, owner = route_pace(cut, limits, known, states)
        legs, route = _route_at_legs(p, owner, cut_starts)
        # the waypoint at each command: the last leg of the piece ending there
        ends = cut_starts[owner + 1]
        k = np.clip(np.searchsorted(ends, at + 1e-7) - 1, 0, len(ends) - 1)
        sprays_at = np.interp(p.distance_at(p.reached_s[k] + latency_s), legs, route)
        # each placement changes the legs it lies on, which can make the next one worse (a lead
        # that makes a short leg slows the vehicle): each switch keeps its best placement tried
        miss = np.abs(sprays_at - want)
        better = miss < best_miss
        best[better], best_miss[better] = at[better], miss[better]
        at = np.clip(at - (sprays_at - want), low, want)
        at = np.where(want - at < np.where(on_arc(at), limits.min_spacing_m, _SNAP_M), want, at)
    return [(float(d), on) for d, (_, on) in zip(best, switches)]


def _times(p: Pace) -> np.ndarray:
    """A time grid fine enough to invert the target's progress (every leg's start, end and reach)."""
    t = np.sort(np.concatenate((p.start_s, p.end_s, p.reached_s, (p.start_s + p.end_s) / 2.0)))
    keep = np.ones(len(t), dtype=bool)
    keep[1:] = t[1:] != t[:-1]
    return t[keep]  # np.unique's values (np.unique would load numpy.ma)
