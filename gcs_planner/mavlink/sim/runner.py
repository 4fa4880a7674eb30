"""The simulated autopilot on a real socket: heartbeat, mission protocol, commands, flight, faults."""

from __future__ import annotations

import csv
import io
import math
import random
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink import mavutil

from ...fileio import write_text_atomic
from ...geo import LocalFrame
from ...mission.items import Cmd, Frame, MissionType, item
from ...mission.profiles import PROFILES
from ..link import encode_message, open_connection, to_received
from ..messages import AutopilotVersion, CommandAck, CommandLong, Heartbeat, ItemInt, StatusText
from .flight import RTL_MODE, FlightModel
from .mission_server import HABITS, MissionServer
from .vehicle import Outgoing, VehicleCore

__all__ = ["Faults", "SimConfig", "SimVehicle", "free_udp_port"]

mav = mavutil.mavlink
ARDUPILOT_AUTO, PX4_AUTO_MAIN, PX4_AUTO_MISSION, PX4_AUTO_RTL = 3, 4, 4, 5


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nobody uses right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass(frozen=True, slots=True)
class Faults:
    """Link faults, both directions: loss, duplication and reordering probabilities, latency."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    latency_ms: float = 0.0
    reboot_after_items: int | None = None
    seed: int = 0


@dataclass(frozen=True, slots=True)
class SimConfig:
    autopilot: str = "ardupilot"
    home: tuple[float, float, float] = (47.397742, 8.545594, 488.0)
    mission_capacity: int | None = None  # None: the profile's
    speed_m_s: float = 5.0
    max_lateral_accel_m_s2: float = 12.5
    boot_s: float = 2.0  # ArduPilot refuses uploads this long after boot (gcs-plan sim --boot-delay)
    timeout_s: float = 1.5
    retries: int = 5
    speedup: float = 1.0
    signing_key: bytes | None = None
    track_path: str | None = None
    system_id: int = 1
    spray_on_pwm: int = 1900
    pump_latency_s: float = 0.3
    fence: bool = True  # keeps fence and rally (False: a vehicle without either)
    mavlink1: str | None = None  # "port": it speaks MAVLink 1 (reads both); "only": it reads only MAVLink 1
    ignores_mission_type: bool = False  # firmware before mission types (ArduPilot 3.x)
    # the spray tank and the battery (None: unlimited); flow = litres_per_m x ground speed while spraying
    tank_l: float | None = None
    battery_min: float | None = None
    litres_per_m: float = 0.0  # rate_l_ha x swath_m / 10,000
    flow_with_speed: bool = True  # the ArduPilot sprayer's pump follows ground speed; False: a fixed-rate pump


def sim_habits(config: SimConfig) -> Any:
    """The profile's mission habits with the configured departures (no fence, old firmware)."""
    from dataclasses import replace

    h = HABITS[config.autopilot]
    if not config.fence:
        h = replace(h, types=frozenset({MissionType.MISSION}), capabilities=(h.capabilities or 0) & ~(16384 | 32768))
    if config.ignores_mission_type:
        h = replace(h, ignores_mission_type=True, capabilities=(h.capabilities or 0) & ~(16384 | 32768))
    return h


class SimVehicle:
    """``start()`` runs the vehicle in a thread; ``stop()`` ends it (and writes the track)."""

    def __init__(self, url: str, config: SimConfig = SimConfig(), faults: Faults = Faults()) -> None:
        self.cfg, self.faults = config, faults
        self.profile = PROFILES[config.autopilot]
        self.conn = open_connection(url, source_system=config.system_id, source_component=1)
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        if config.signing_key is not None:
            self.conn.setup_signing(config.signing_key, sign_outgoing=True, allow_unsigned_callback=lambda *a: False)
        lat, lon, alt = config.home
        self.frame = LocalFrame(lat, lon, alt)
        home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=round(lat * 1e7), y=round(lon * 1e7), z=alt)
        caps = {
            0: config.mission_capacity or self.profile.mission_capacity,
            1: self.profile.fence_capacity,
            2: self.profile.rally_capacity,
        }
        now = time.monotonic()
        self.server = MissionServer(
            self.profile,
            home,
            caps,
            habits=sim_habits(config),
            ready_at=now + (config.boot_s if self.profile.home_at_seq0 else 0.0),
            timeout_s=config.timeout_s,
            retries=config.retries,
        )
        self.core = VehicleCore(self.server, config.system_id, 1, mavlink1=config.mavlink1)
        self.flight = FlightModel(
            self.frame,
            config.speed_m_s,
            config.max_lateral_accel_m_s2,
            spray_on_pwm=config.spray_on_pwm,
            pump_latency_s=config.pump_latency_s,
            litres_per_m=config.litres_per_m,
            flow_with_speed=config.flow_with_speed,
            tank_l=config.tank_l,
            battery_s=None if config.battery_min is None else 60.0 * config.battery_min,
        )
        self.rng = random.Random(faults.seed)
        self._out: list[tuple[float, Any]] = []  # (release time, message)
        self._held: tuple[Any, float] | None = None  # a message held back to be reordered, and since when
        self._items_seen = 0
        self._silent_until = 0.0
        self._gcs: tuple[int, int] = (255, 190)
        self._mode_auto = False
        self._heard_gcs = False
        self._sent_current, self._sent_reached = -1, 0  # of the mission flying: reset by MISSION_START
        self._stop = threading.Event()
        self._start_requested = threading.Event()
        self._thread: threading.Thread | None = None
        self.on_event: Callable[[str], None] | None = None

    # -- faults ---------------------------------------------------------------------------------
    def _emit(self, msg: Any, now: float) -> None:
        """Queue an outgoing message through the fault model."""
        f = self.faults
        if self.rng.random() < f.loss:
            return
        copies = 2 if self.rng.random() < f.duplicate else 1
        for _ in range(copies):
            self._out.append((now + f.latency_ms / 1000.0, msg))

    def _flush(self, now: float) -> None:
        ready = [m for t, m in self._out if t <= now]
        self._out = [(t, m) for t, m in self._out if t > now]
        for m in ready:
            if self.rng.random() < self.faults.reorder and self._held is None:
                self._held = (m, now)  # goes out after the next one, or a few milliseconds late
                continue
            self._write(m)
            if self._held is not None:
                self._write(self._held[0])
                self._held = None
        if self._held is not None and now - self._held[1] > 0.003:
            self._write(self._held[0])
            self._held = None

    def _write(self, m: Any) -> None:
        try:
            self.conn.mav.send(m, force_mavlink1=self.cfg.mavlink1 is not None)
        except OSError:
            pass  # no ground station yet

    def _incoming(self) -> list[Any]:
        got = []
        while True:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                break
            if m.get_type() == "BAD_DATA":
                continue
            if self.rng.random() < self.faults.loss:
                continue
            got.append(m)
            if self.rng.random() < self.faults.duplicate:
                got.append(m)
        if len(got) > 1 and self.rng.random() < self.faults.reorder:
            got[-1], got[-2] = got[-2], got[-1]
        return got

    # -- the loop -------------------------------------------------------------------------------
    def start(self) -> SimVehicle:
        self._thread = threading.Thread(target=self.run, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
        self.write_track()
        self.conn.close()

    def run(self) -> None:
        last_beat = last_pos = 0.0
        last_step = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now < self._silent_until:  # rebooting: deaf and mute
                self._incoming()
                self._out.clear()
                time.sleep(0.01)
                last_step = now
                continue
            for m in self._incoming():
                self._handle(m, now)
            if self._start_requested.is_set() and self.server.stored[MissionType.MISSION]:
                self._start_requested.clear()
                self.flight.armed, self._mode_auto = True, True
                self._start_flying(self.server.stored[MissionType.MISSION])
            self._send(self.core.tick(now), now)
            if now - last_beat >= 1.0:
                self._heartbeat(now)
                last_beat = now
            dt = (now - last_step) * self.cfg.speedup
            last_step = now
            while dt > 1e-9:
                step = min(dt, 0.05)
                self.flight.step(step)
                dt -= step
            if self.flight.running and self.flight.current != self._sent_current:
                self._sent_current = self.flight.current
                # total: the last item's seq where home is item 0 (MAVLink: home is not counted)
                total = len(self.flight.items) - (1 if self.profile.home_at_seq0 else 0)
                self._emit(self.conn.mav.mission_current_encode(self.flight.current, total, 0, 0), now)
            while self.flight.texts:
                self._send([Outgoing(StatusText(self.flight.texts.pop(0)), None)], now)
            while self._sent_reached < len(self.flight.reached):
                self._emit(self.conn.mav.mission_item_reached_encode(self.flight.reached[self._sent_reached]), now)
                self._sent_reached += 1
            if now - last_pos >= 0.2:
                self._position(now)
                last_pos = now
            self._flush(now)
            self._wait(0.002 if not self._out else 0.0005)

    def _wait(self, timeout_s: float) -> None:
        """Sleep until data arrives or ``timeout_s`` passes (answers go out at once)."""
        port = getattr(self.conn, "port", None)
        try:
            if port is not None:
                select.select([port], [], [], timeout_s)
                return
        except (OSError, ValueError, TypeError):
            pass
        time.sleep(timeout_s)

    def _send(self, out: list[Outgoing], now: float) -> None:
        for o in out:
            m = o.msg
            if isinstance(m, StatusText):
                self._emit(self.conn.mav.statustext_encode(mav.MAV_SEVERITY_WARNING, m.text.encode()[:50]), now)
            elif isinstance(m, AutopilotVersion):
                self._emit(
                    self.conn.mav.autopilot_version_encode(
                        m.capabilities, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0
                    ),
                    now,
                )
            elif isinstance(m, CommandAck):
                ts, tc = o.target or (0, 0)
                self._emit(self.conn.mav.command_ack_encode(m.command, m.result, 0, 0, ts, tc), now)
            elif not isinstance(m, Heartbeat):
                self._emit(encode_message(self.conn, m, o.target or self._gcs), now)  # type: ignore[arg-type]

    def _heartbeat(self, now: float) -> None:
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.flight.armed else 0)
        ap = self.profile.autopilot_id
        custom = (
            (ARDUPILOT_AUTO if self.profile.home_at_seq0 else (PX4_AUTO_MAIN << 16) | (PX4_AUTO_MISSION << 24))
            if self._mode_auto
            else 0
        )
        if self.flight.rtl_reason is not None and self.flight.armed:
            custom = RTL_MODE if self.profile.home_at_seq0 else (PX4_AUTO_MAIN << 16) | (PX4_AUTO_RTL << 24)
        state = mav.MAV_STATE_ACTIVE if self.flight.armed else mav.MAV_STATE_STANDBY
        self._emit(self.conn.mav.heartbeat_encode(mav.MAV_TYPE_QUADROTOR, ap, base, custom, state), now)

    def _position(self, now: float) -> None:
        f = self.flight
        ((lat, lon),) = self.frame.to_geo(np.array([[f.x, f.y]]))
        v = f.speed_m_s if f.running else 0.0
        vx, vy = v * math.sin(f.heading), v * math.cos(f.heading)  # north, east cm/s below
        self._emit(
            self.conn.mav.global_position_int_encode(
                int(f.t * 1000) & 0xFFFFFFFF,
                round(lat * 1e7),
                round(lon * 1e7),
                int((self.cfg.home[2] + f.alt) * 1000),
                int(f.alt * 1000),
                int(vy * 100),
                int(vx * 100),
                0,
                int(math.degrees(math.pi / 2 - f.heading) % 360 * 100),
            ),
            now,
        )

    def _handle(self, m: Any, now: float) -> None:
        rx = to_received(m)
        if rx is None or not self.core.addressed_to_me(rx):
            return None  # meant for someone else
        if isinstance(rx.msg, Heartbeat):
            if not self._heard_gcs:
                self._heard_gcs = True  # a new ground station: tell it at once who we are
                self._heartbeat(now)
            return None
        self._gcs = rx.src
        if isinstance(rx.msg, CommandLong) and not self.core.handles_command(rx.msg):
            if self.cfg.mavlink1 == "only" and not rx.mavlink1:
                return None
            return self._command(m, now)
        if isinstance(rx.msg, ItemInt):
            self._items_seen += 1
            n = self.faults.reboot_after_items
            if n is not None and self._items_seen == n:
                self._reboot(now)
                return None
        # ArduPilot explains a refusal in a STATUSTEXT before its MISSION_ACK: the core keeps that order
        self._send(self.core.receive(rx, now), now)
        return None

    def _reboot(self, now: float) -> None:
        self.server.abort()
        self._silent_until = now + 1.0
        self.server.ready_at = now + 1.0 + (self.cfg.boot_s if self.profile.home_at_seq0 else 0.0)
        if self.on_event:
            self.on_event("reboot")

    def _command(self, m: Any, now: float) -> None:
        result = mav.MAV_RESULT_ACCEPTED
        if m.command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            self.flight.armed = m.param1 > 0.5
        elif m.command == mav.MAV_CMD_DO_SET_MODE:
            self._mode_auto = int(m.param2) in (ARDUPILOT_AUTO, PX4_AUTO_MAIN)
        elif m.command == mav.MAV_CMD_MISSION_START:
            items = self.server.stored[MissionType.MISSION]
            if not self.flight.armed or not items:
                result = mav.MAV_RESULT_DENIED
            else:
                self._start_flying(items)
        else:
            result = mav.MAV_RESULT_UNSUPPORTED
        self._emit(
            self.conn.mav.command_ack_encode(m.command, result, 0, 0, m.get_srcSystem(), m.get_srcComponent()), now
        )

    def _start_flying(self, items: list[Any]) -> None:
        if self.flight.landed:
            self.flight.refill()  # on the ground between sorties: tank filled, battery swapped
        self.flight.load(items, 1 if self.profile.home_at_seq0 else 0)
        self.flight.running = True
        self._sent_current, self._sent_reached = -1, 0

    def start_mission(self) -> None:
        """Arm, AUTO and fly the stored mission, as a ground station's commands would (safe from
        another thread: the vehicle's loop does it), for tests whose ground station only listens."""
        self._start_requested.set()

    def write_track(self) -> None:
        if not self.cfg.track_path or not self.flight.track:
            return
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["time_s", "lat_deg", "lon_deg", "alt_m", "speed_m_s", "spraying"])
        pts = self.flight.track
        ll = self.frame.to_geo(np.array([[p.x_m, p.y_m] for p in pts]))
        for p, (lat, lon) in zip(pts, ll):
            w.writerow(
                [f"{p.t_s:.2f}", f"{lat:.8f}", f"{lon:.8f}", f"{p.alt_m:.2f}", f"{p.speed_m_s:.2f}", int(p.spraying)]
            )
        write_text_atomic(self.cfg.track_path, buf.getvalue())
