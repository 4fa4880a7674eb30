"""MAVSDK (the mavsdk wheel, native binding) as an independent peer, on 127.0.0.1 ports picked here."""

from __future__ import annotations

import contextlib
import socket
import sys
import threading
import time
from collections.abc import Iterator

from pymavlink import mavutil


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def mavsdk_ground_station_with_fake_autopilot(autopilot_id: int) -> Iterator[object]:
    """A MAVSDK ground station that sees an autopilot of type ``autopilot_id`` (3 ArduPilot, 12 PX4).

    The autopilot is only a pymavlink HEARTBEAT sender: enough for MAVSDK to know the firmware,
    which decides how it imports a .plan (ArduPilot gets home as item 0). Yields MissionRaw.
    """
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw

    port = free_udp_port()
    gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    gcs.add_any_connection(f"udpin://127.0.0.1:{port}")
    ap = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
    stop = threading.Event()

    def beat() -> None:
        while not stop.is_set():
            ap.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR, autopilot_id, 0, 0, 0)
            stop.wait(0.1)

    t = threading.Thread(target=beat, daemon=True)
    t.start()
    try:
        system = gcs.first_autopilot(5.0)
        assert system is not None, "MAVSDK saw no autopilot"
        time.sleep(0.2)  # let MAVSDK read the autopilot type from a few heartbeats
        yield MissionRaw(system)
    finally:
        stop.set()
        t.join(1.0)
        ap.close()
        gcs.destroy()


@contextlib.contextmanager
def mavsdk_mission_server() -> Iterator[tuple[int, list]]:
    """MAVSDK's autopilot-side mission implementation (MissionRawServer) listening on a free port.

    Yields (port, incoming): each upload MAVSDK accepts appends (result, mission items) to
    ``incoming``.
    """
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer

    port = free_udp_port()
    ap = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    ap.add_any_connection(f"udpin://127.0.0.1:{port}")
    server = MissionRawServer(ap.server_component())
    incoming: list = []
    server.subscribe_incoming_mission(lambda result, plan, _ud: incoming.append((result, plan.mission_items)))
    try:
        yield port, incoming
    finally:
        ap.destroy()


def wait_for(predicate, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def write_waypoints(path, n: int) -> None:
    """A QGC WPL 110 file: home, then ``n`` waypoints in frame 3, 1 m apart."""
    rows = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t47.39774200\t8.54559400\t488\t1"]
    for k in range(1, n + 1):
        rows.append(f"{k}\t0\t3\t16\t0\t0\t0\t0\t{47.397742 + k * 1e-6:.8f}\t{8.545594 + k * 7e-7:.8f}\t3\t1")
    path.write_text("\n".join(rows) + "\n")


def upload_command(path, port: int, timeout_s: float = 0.5, retries: int = 10) -> list[str]:
    """``gcs-plan upload FILE.waypoints --autopilot generic --json`` to 127.0.0.1:``port``."""
    return [
        sys.executable, "-m", "gcs_planner", "upload", str(path), "--port", f"udpout:127.0.0.1:{port}",
        "--autopilot", "generic", "--json", "--timeout", str(timeout_s), "--retries", str(retries),
    ]  # fmt: skip
