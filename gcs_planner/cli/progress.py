"""Live mission progress: item k of n, sortie, % of the area sprayed, litres left, ETA.

The arithmetic, tested without a vehicle (``progress_output`` shows it and reads the link):

- ``MissionPlan`` / ``JobPlan``: what each mission item plans (distance, sprayed metres and time
  from the start of its mission), read from the mission items themselves;
- ``Tracker``: telemetry events in (``Current`` for MISSION_CURRENT, and the link's ``ItemReached``,
  ``Position``, ``Heartbeat``, ``StatusText``, each with the time it arrived), a ``Progress`` out.
  No I/O, no clock of its own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..mavlink.messages import Autopilot, Heartbeat, ItemReached, Position, StatusText
from ..mavlink.sim.flight import NAV_COMMANDS, RTL_MODE, pump_switch
from ..mission.items import Cmd, MissionItem

if TYPE_CHECKING:
    from ..geo import LocalFrame

__all__ = [
    "Current",
    "is_rtl",
    "MissionPlan",
    "JobPlan",
    "Progress",
    "Tracker",
    "from_mavlink",
    "clock_text",
]

MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_TYPE_GCS = 6
_PACE_AFTER_S = 5.0  # planned seconds flown before the observed pace scales the ETA


# -- telemetry events ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Current:
    """MISSION_CURRENT: the item the vehicle flies to; ``total`` as the vehicle reports it (0: unknown)."""

    seq: int
    total: int = 0


Event = Current | ItemReached | Position | Heartbeat | StatusText


def from_mavlink(m: Any) -> Event | None:
    """A pymavlink message as a progress event (None for the others)."""
    if m.get_type() == "MISSION_CURRENT":
        return Current(int(m.seq), int(getattr(m, "total", 0) or 0))
    from ..mavlink.link import to_message  # pymavlink loads only when a link is read

    msg = to_message(m)
    return msg if isinstance(msg, ItemReached | Position | Heartbeat | StatusText) else None


def is_rtl(hb: Heartbeat) -> bool:
    """RTL: ArduCopter's mode 6; PX4's AUTO (main mode 4) with sub mode RTL (5)."""
    mode = hb.custom_mode
    if hb.autopilot == Autopilot.ARDUPILOTMEGA:
        return mode == RTL_MODE
    return hb.autopilot == Autopilot.PX4 and (mode >> 16 & 0xFF, mode >> 24 & 0xFF) == (4, 5)


# -- what the mission plans, item by item -------------------------------------------------------
@dataclass(frozen=True, slots=True)
class MissionPlan:
    """One mission's plan per item: where the vehicle is when it reaches item ``seq``, and how far,
    how much sprayed and how long from the mission's start (at the commanded speeds).

    Arrays are indexed by seq; a DO item shares the position of the navigation item before it.
    """

    xy: np.ndarray  # (n, 2) local metres
    dist_m: np.ndarray
    sprayed_m: np.ndarray
    time_s: np.ndarray
    first: int  # the first item flown (1 on ArduPilot: 0 is home)

    @classmethod
    def from_items(
        cls, items: Sequence[MissionItem], frame: LocalFrame, cruise_m_s: float, on_pwm: int = 1900, first: int = 0
    ) -> MissionPlan:
        n = len(items)
        xy, dist, spr, tim = np.zeros((n, 2)), np.zeros(n), np.zeros(n), np.zeros(n)
        located = [k for k, it in enumerate(items) if it.command in NAV_COMMANDS and (it.x or it.y)]
        pts = frame.to_local(np.array([[items[k].lat_deg, items[k].lon_deg] for k in located]).reshape(-1, 2))
        where = dict(zip(located, map(tuple, pts)))
        here = where.get(located[0], (0.0, 0.0)) if located else (0.0, 0.0)
        home = here
        speed, pump = cruise_m_s, False
        d = s = t = 0.0
        for k, it in enumerate(items):
            if k >= first:
                if it.command == Cmd.NAV_RETURN_TO_LAUNCH:
                    nxt = home
                else:
                    nxt = where.get(k, here)
                leg = math.hypot(nxt[0] - here[0], nxt[1] - here[1])
                d, t = d + leg, t + leg / max(speed, 0.1)
                s += leg if pump else 0.0
                here = nxt
                if it.command == Cmd.DO_CHANGE_SPEED and it.param2 > 0:
                    speed = it.param2
                on = pump_switch(it, on_pwm)
                pump = pump if on is None else on
            xy[k], dist[k], spr[k], tim[k] = here, d, s, t
        return cls(xy, dist, spr, tim, first)

    @property
    def last(self) -> int:
        return len(self.dist_m) - 1

    @property
    def total_s(self) -> float:
        return float(self.time_s[-1]) if len(self.time_s) else 0.0

    @property
    def total_sprayed_m(self) -> float:
        return float(self.sprayed_m[-1]) if len(self.sprayed_m) else 0.0

    def at(self, seq: int, xy: tuple[float, float] | None) -> tuple[float, float]:
        """(sprayed metres, planned seconds) flying to item ``seq`` from ``xy`` (None: at the item before)."""
        seq = min(max(seq, self.first), self.last)
        if seq <= self.first:
            return float(self.sprayed_m[seq]), float(self.time_s[seq])
        a, b = self.xy[seq - 1], self.xy[seq]
        frac = 0.0
        leg = b - a
        ll = float(leg @ leg)
        if xy is not None and ll > 1e-9:
            frac = float(np.clip((np.asarray(xy) - a) @ leg / ll, 0.0, 1.0))
        s0, s1 = self.sprayed_m[seq - 1], self.sprayed_m[seq]
        t0, t1 = self.time_s[seq - 1], self.time_s[seq]
        return float(s0 + frac * (s1 - s0)), float(t0 + frac * (t1 - t0))


@dataclass(frozen=True, slots=True)
class JobPlan:
    """A job of one or more missions (sorties) flown in turn, with its litres.

    ``litres_per_m``: rate x swath / 10,000 (0 without a rate); ``tank_l``: None without a tank;
    ``home_at_seq0``: the autopilot keeps home as item 0 (ArduPilot), so MISSION_CURRENT's total
    is the item count less one.
    """

    frame: LocalFrame
    missions: tuple[MissionPlan, ...]
    split: bool  # a job split into sorties (else one mission)
    litres_per_m: float = 0.0
    tank_l: float | None = None
    home_at_seq0: bool = True

    @property
    def sprayed_m(self) -> float:
        return sum(m.total_sprayed_m for m in self.missions)

    def sprayed_before(self, index: int) -> float:
        return sum(m.total_sprayed_m for m in self.missions[:index])

    def time_after(self, index: int) -> float:
        return sum(m.total_s for m in self.missions[index + 1 :])

    def match(self, total: int) -> int | None:
        """The one mission whose item count gives MISSION_CURRENT's ``total`` (None: none or several)."""
        want = [k for k, m in enumerate(self.missions) if m.last + (0 if self.home_at_seq0 else 1) == total]
        return want[0] if len(want) == 1 else None


# -- the tracker --------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Progress:
    """Where the flight stands. Keys of ``to_json`` are documented in the README ("monitor")."""

    t_s: float  # since the first message
    item: int | None  # MISSION_CURRENT seq
    items: int | None  # the last item's seq (ArduPilot: items flown, home excluded)
    sortie: int | None  # from 1; None: not a split job, or not known
    sorties: int | None
    sprayed_pct: float | None  # of the job's planned sprayed length (the area, swath x length)
    litres_left: float | None  # in the tank (refilled each sortie)
    eta_s: float | None  # to the end of this mission, at the pace flown so far
    job_eta_s: float | None  # to the end of the job's flying (later sorties at their planned time)
    lat_deg: float | None
    lon_deg: float | None
    armed: bool
    rtl: bool  # left the mission for home (a failsafe, or RTL mode)
    done: bool  # the mission's last item reached

    def to_json(self) -> dict[str, Any]:
        def r(v: float | None, nd: int) -> float | None:
            return None if v is None else round(v, nd)

        return {
            "type": "progress",
            "t_s": r(self.t_s, 1),
            "item": self.item,
            "items": self.items,
            "sortie": self.sortie,
            "sorties": self.sorties,
            "sprayed_pct": r(self.sprayed_pct, 2),
            "litres_left": r(self.litres_left, 2),
            "eta_s": r(self.eta_s, 0),
            "job_eta_s": r(self.job_eta_s, 0),
            "lat_deg": r(self.lat_deg, 7),
            "lon_deg": r(self.lon_deg, 7),
            "armed": self.armed,
            "rtl": self.rtl,
            "done": self.done,
        }

    def line(self) -> str:
        """The plain progress line."""
        parts = []
        if self.sortie is not None and self.sorties is not None:
            parts.append(f"sortie {self.sortie}/{self.sorties}")
        parts.append(f"item {'-' if self.item is None else self.item}/{'-' if self.items is None else self.items}")
        if self.sprayed_pct is not None:
            parts.append(f"sprayed {self.sprayed_pct:5.1f} %")
        if self.litres_left is not None:
            parts.append(f"tank {self.litres_left:5.1f} L")
        if self.eta_s is not None:
            parts.append(f"ETA {clock_text(self.eta_s)}")
        if self.job_eta_s is not None and self.sorties is not None and self.sortie != self.sorties:
            parts.append(f"job {clock_text(self.job_eta_s)}")
        if self.rtl:
            parts.append("RTL")
        elif self.done:
            parts.append("done")
        return "  ".join(parts)


def clock_text(seconds: float) -> str:
    """``m:ss``, or ``h:mm:ss`` from an hour."""
    s = max(0, round(seconds))
    h, rest = divmod(s, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


@dataclass
class Tracker:
    """Telemetry in, ``Progress`` out. ``job``: the planned job (None: items only); ``sortie``: the
    mission being flown (index from 0), else matched by MISSION_CURRENT's total when one fits."""

    job: JobPlan | None = None
    sortie: int | None = None
    _t0: float | None = None
    _item: int | None = None
    _total: int | None = None
    _xy: tuple[float, float] | None = None
    _ll: tuple[float, float] | None = None
    _armed: bool = False
    _rtl: bool = False
    _done: bool = False
    _started: float | None = None  # when the vehicle first flew to an item past the first
    _texts: list[str] = field(default_factory=list)

    def start_mission(self, sortie: int | None) -> None:
        """A new mission (the next sortie) is about to fly."""
        self.sortie = sortie
        self._item = self._total = None
        self._rtl = self._done = False
        self._started = None

    def feed(self, ev: Event, now_s: float) -> None:
        if self._t0 is None:
            self._t0 = now_s
        if isinstance(ev, Current):
            self._item = ev.seq
            if ev.total:
                self._total = ev.total
                if self.sortie is None and self.job is not None:
                    self.sortie = self.job.match(ev.total)
            plan = self._plan()
            if self._started is None and (plan is None or ev.seq > plan.first):
                self._started = now_s
        elif isinstance(ev, ItemReached):
            # reached: the vehicle is at least there (its MISSION_CURRENT may come later, or be lost);
            # before any MISSION_CURRENT the mission's size and sortie are unknown: no item yet
            if self._item is not None:
                self._item = max(self._item, ev.seq)
            plan = self._plan()
            if plan is not None and ev.seq >= plan.last:
                self._done = True
        elif isinstance(ev, Position):
            self._ll = (ev.lat_deg, ev.lon_deg)
            if self.job is not None:
                x, y = self.job.frame.to_local(np.array([[ev.lat_deg, ev.lon_deg]]))[0]
                self._xy = (float(x), float(y))
        elif isinstance(ev, Heartbeat):
            if ev.vehicle_type == MAV_TYPE_GCS:
                return
            self._armed = bool(ev.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
            self._rtl = self._rtl or (self._armed and is_rtl(ev))
        elif isinstance(ev, StatusText):
            if "RTL" in ev.text:
                self._rtl = True

    def _plan(self) -> MissionPlan | None:
        if self.job is None:
            return None
        if self.sortie is None:
            return self.job.missions[0] if len(self.job.missions) == 1 else None
        return self.job.missions[self.sortie]

    def state(self, now_s: float) -> Progress:
        job, plan = self.job, self._plan()
        index = self.sortie if self.sortie is not None else (0 if job is not None and len(job.missions) == 1 else None)
        sprayed_pct = litres_left = eta = job_eta = None
        items = self._total
        if plan is not None and job is not None and index is not None:
            items = plan.last
            sprayed, planned_t = plan.at(self._item if self._item is not None else plan.first, self._xy)
            if self._done:
                sprayed, planned_t = plan.total_sprayed_m, plan.total_s
            total = job.sprayed_m
            if total > 0:
                sprayed_pct = 100.0 * (job.sprayed_before(index) + sprayed) / total
            if job.tank_l is not None and job.litres_per_m > 0:
                litres_left = max(0.0, job.tank_l - job.litres_per_m * sprayed)
            pace = 1.0  # observed seconds per planned second (ArduCopter flies densified turns slowly)
            if self._started is not None and planned_t > _PACE_AFTER_S:
                pace = (now_s - self._started) / planned_t
            eta = max(0.0, plan.total_s - planned_t) * pace
            job_eta = eta + job.time_after(index) * pace
        sorties = len(job.missions) if job is not None and job.split else None
        return Progress(
            t_s=now_s - (self._t0 if self._t0 is not None else now_s),
            item=self._item,
            items=items,
            sortie=None if sorties is None or self.sortie is None else self.sortie + 1,
            sorties=sorties,
            sprayed_pct=sprayed_pct,
            litres_left=litres_left,
            eta_s=eta,
            job_eta_s=job_eta,
            lat_deg=None if self._ll is None else self._ll[0],
            lon_deg=None if self._ll is None else self._ll[1],
            armed=self._armed,
            rtl=self._rtl,
            done=self._done,
        )
