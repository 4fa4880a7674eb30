"""ArduCopter SITL on 127.0.0.1 for the tests: start it, upload with the project's CLI, fly AUTO, record.

The SITL binary is the developer's own build, named by ``ARDUPILOT_SITL``; nothing here builds it.
Run as a script to fly one mission file and print the flown clearance per zone::

    ARDUPILOT_SITL=.../arducopter python -m sitl_tests.ardupilot MISSION.toml [--speedup 10]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink import mavutil

from gcs_planner.track import Track, zone_clearance

ROOT = Path(__file__).resolve().parents[1]
mav = mavutil.mavlink
WPNAV_PARAMS = ("WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_ACCEL_C", "WPNAV_JERK", "WPNAV_RADIUS", "ATC_INPUT_TC")
GUIDED = 4


def _port_free(port: int, kind: int = socket.SOCK_STREAM) -> bool:
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_instance(first: int = 11, last: int = 90) -> int:
    """A SITL instance number whose ports (TCP 5760 + 10 I .. + 3, UDP RC in 5501 + 10 I) are all free."""
    for i in range(first, last):
        base = 5760 + 10 * i
        if all(_port_free(base + k) for k in range(4)) and _port_free(5501 + 10 * i, socket.SOCK_DGRAM):
            return i
    raise RuntimeError(f"no free SITL instance between {first} and {last}")


def default_params(binary: str) -> Path | None:
    """copter.parm of the ArduPilot tree the binary was built in (build/sitl/bin/arducopter)."""
    env = os.environ.get("ARDUPILOT_SITL_DEFAULTS")
    if env:
        return Path(env)
    p = Path(binary).resolve().parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm"
    return p if p.exists() else None


@dataclass
class Sitl:
    """A running ArduCopter SITL; ``url`` is its first serial port (TCP on 127.0.0.1)."""

    proc: subprocess.Popen[bytes]
    port: int
    workdir: Path

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{self.port}"


@contextlib.contextmanager
def run_sitl(binary: str, home: tuple[float, float, float], speedup: float = 10.0) -> Iterator[Sitl]:
    """Start SITL at ``home`` (lat, lon, alt AMSL) in a scratch directory; stop it afterwards."""
    instance = free_instance()
    port = 5760 + 10 * instance
    work = Path(tempfile.mkdtemp(prefix="gcs-sitl-"))
    args = [binary, "--model", "+", "--speedup", f"{speedup:g}", "-I", str(instance)]
    args += ["--home", f"{home[0]:.8f},{home[1]:.8f},{home[2]:.2f},0"]
    parm = default_params(binary)
    if parm is not None:
        args += ["--defaults", str(parm)]
    log = open(work / "sitl.log", "wb")  # noqa: SIM115  # closed with the process
    proc = subprocess.Popen(args, cwd=work, stdout=log, stderr=subprocess.STDOUT)
    try:
        end = time.monotonic() + 30.0
        while _port_free(port) and time.monotonic() < end:  # listening once the port is taken
            if proc.poll() is not None:
                raise RuntimeError(f"SITL exited at start ({proc.returncode}): see {work / 'sitl.log'}")
            time.sleep(0.1)
        yield Sitl(proc, port, work)
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
        log.close()


def gcs(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``gcs-plan ARGS`` as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )


@dataclass
class Flight:
    """What the vehicle reported while it flew: GLOBAL_POSITION_INT rows and the WPNAV parameters."""

    t_s: list[float] = field(default_factory=list)
    lat_deg: list[float] = field(default_factory=list)
    lon_deg: list[float] = field(default_factory=list)
    alt_m: list[float] = field(default_factory=list)
    speed_m_s: list[float] = field(default_factory=list)
    params: dict[str, float] = field(default_factory=dict)
    reached: list[int] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)

    def track(self, airborne_m: float = 1.0) -> Track:
        """The track while above ``airborne_m`` (relative altitude)."""
        keep = np.asarray(self.alt_m) >= airborne_m
        n = int(keep.sum())
        return Track(
            np.asarray(self.t_s)[keep],
            np.column_stack([self.lat_deg, self.lon_deg])[keep].reshape(n, 2),
            np.asarray(self.alt_m)[keep],
            np.asarray(self.speed_m_s)[keep],
            np.zeros(n, dtype=bool),
        )


def _command(conn: mavutil.mavfile, cmd: int, *params: float, timeout_s: float = 5.0) -> int:
    """COMMAND_LONG, resent each second until its COMMAND_ACK; the MAV_RESULT (-1 on silence)."""
    p = list(params) + [0.0] * (7 - len(params))
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        conn.mav.command_long_send(conn.target_system, conn.target_component, cmd, 0, *p)
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        if m is not None and m.command == cmd:
            return int(m.result)
    return -1


def read_params(conn: mavutil.mavfile, names: tuple[str, ...] = WPNAV_PARAMS) -> dict[str, float]:
    out: dict[str, float] = {}
    for name in names:
        for _ in range(5):
            conn.mav.param_request_read_send(conn.target_system, conn.target_component, name.encode(), -1)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if m is not None and m.param_id == name:
                out[name] = float(m.param_value)
                break
    return out


def set_params(conn: mavutil.mavfile, values: dict[str, float]) -> None:
    for name, value in values.items():
        conn.mav.param_set_send(conn.target_system, conn.target_component, name.encode(), value, 9)
        conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=2.0)


def fly_uploaded_mission(
    url: str, timeout_s: float = 600.0, rate_hz: float = 20.0, params: dict[str, float] | None = None
) -> Flight:
    """GUIDED, arm (retrying until the pre-arm checks pass), MISSION_START (AUTO from the first item);
    record GLOBAL_POSITION_INT until the vehicle has landed and disarmed."""
    conn = mavutil.mavlink_connection(url, source_system=250, source_component=190, dialect="ardupilotmega")
    flight = Flight()
    try:
        conn.wait_heartbeat(timeout=60)
        if params:
            set_params(conn, params)
        flight.params = read_params(conn)
        interval_us = 1e6 / rate_hz
        _command(conn, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, interval_us)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:  # EKF and GPS need a while after boot
            if _command(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED) == 0:
                if _command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0:
                    break
            time.sleep(1.0)
        else:
            raise TimeoutError(f"SITL would not arm within {timeout_s:g} s: {flight.texts[-3:]}")
        if _command(conn, mav.MAV_CMD_MISSION_START, 0, 0) != 0:
            raise RuntimeError("MISSION_START refused")
        armed_seen = False
        while time.monotonic() < end:
            m = conn.recv_match(blocking=True, timeout=1.0)
            if m is None:
                continue
            t = m.get_type()
            if t == "GLOBAL_POSITION_INT":
                flight.t_s.append(m.time_boot_ms / 1000.0)
                flight.lat_deg.append(m.lat / 1e7)
                flight.lon_deg.append(m.lon / 1e7)
                flight.alt_m.append(m.relative_alt / 1000.0)
                flight.speed_m_s.append(float(np.hypot(m.vx, m.vy)) / 100.0)
            elif t == "MISSION_ITEM_REACHED":
                flight.reached.append(int(m.seq))
            elif t == "STATUSTEXT":
                flight.texts.append(str(m.text))
            elif t == "HEARTBEAT" and m.get_srcSystem() == conn.target_system and m.type != mav.MAV_TYPE_GCS:
                armed = bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                if armed_seen and not armed:
                    return flight
                armed_seen = armed_seen or armed
        raise TimeoutError(f"the mission did not end within {timeout_s:g} s (reached {flight.reached[-1:]})")
    finally:
        conn.close()


def main(argv: list[str] | None = None) -> int:
    from gcs_planner.pipeline import plan_mission
    from gcs_planner.spec import load_mission

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mission")
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="set before flying")
    ap.add_argument("--track", help="save the flown track (npz)")
    a = ap.parse_args(argv)
    binary = os.environ["ARDUPILOT_SITL"]
    spec = load_mission(a.mission)
    bundle = plan_mission(spec).bundle
    assert bundle is not None
    with run_sitl(binary, (bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m), a.speedup) as sitl:
        up = gcs("upload", a.mission, "--port", sitl.url, "--wait", "60")
        if up.returncode != 0:
            print(up.stdout, up.stderr, file=sys.stderr)
            return 1
        params = {k: float(v) for k, v in (p.split("=", 1) for p in a.param)}
        flight = fly_uploaded_mission(sitl.url, params=params)
    track = flight.track()
    if a.track:
        np.savez(a.track, t=track.t_s, latlon=track.latlon, alt=track.alt_m, speed=track.speed_m_s)
    print("params", flight.params)
    print(
        f"flight {track.t_s[-1] - track.t_s[0]:.1f} s, {len(track.t_s)} positions, "
        f"tracking margin {spec.vehicle.tracking_margin_m} m"
    )
    for c in zone_clearance(track, spec):
        print(f"{c.zone:6s} {c.clearance_m:+.3f} m at ({c.x_m:.2f}, {c.y_m:.2f}) t={c.t_s:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
