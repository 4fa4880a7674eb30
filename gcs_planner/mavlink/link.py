"""The only pymavlink socket code: connections, heartbeat, discovery, signing, message conversion."""

from __future__ import annotations

import hashlib
import os
import threading
import time
from dataclasses import dataclass
from typing import Any

from pymavlink import mavutil

from ..errors import InputError, LinkError
from ..mission.items import MissionItem
from .messages import Ack, ClearAll, Count, ItemInt, Message, Request, RequestList

__all__ = ["Link", "Vehicle", "signing_key", "to_message", "send_message", "encode_message"]

mav = mavutil.mavlink
GCS_SYSTEM, GCS_COMPONENT = 255, mav.MAV_COMP_ID_MISSIONPLANNER


def signing_key(text: str) -> bytes:
    """A MAVLink 2 signing key: 64 hex digits, ``env:NAME`` (read from that variable), or a passphrase
    (hashed with SHA-256)."""
    if text.startswith("env:"):
        name = text[4:]
        if name not in os.environ:
            raise InputError("--signing-key", "env", f"environment variable {name!r} is not set")
        text = os.environ[name]
    try:
        if len(text) == 64:
            return bytes.fromhex(text)
    except ValueError:
        pass
    return hashlib.sha256(text.encode("utf-8")).digest()


@dataclass(frozen=True, slots=True)
class Vehicle:
    """The autopilot found by discovery."""

    system: int
    component: int
    autopilot: int  # MAV_AUTOPILOT: 3 ArduPilot, 12 PX4
    vehicle_type: int


def to_message(m: Any) -> Message | None:
    """A pymavlink mission message as a protocol value (None for anything else)."""
    t = m.get_type()
    if t == "MISSION_COUNT":
        return Count(m.count, getattr(m, "mission_type", 0), getattr(m, "opaque_id", 0))
    if t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        return Request(m.seq, getattr(m, "mission_type", 0), legacy=t == "MISSION_REQUEST")
    if t == "MISSION_ITEM_INT":
        return ItemInt(
            MissionItem(
                m.target_system,
                m.target_component,
                m.seq,
                m.frame,
                m.command,
                m.current,
                m.autocontinue,
                m.param1,
                m.param2,
                m.param3,
                m.param4,
                m.x,
                m.y,
                m.z,
                getattr(m, "mission_type", 0),
            )
        )
    if t == "MISSION_ACK":
        return Ack(m.type, getattr(m, "mission_type", 0), getattr(m, "opaque_id", 0))
    if t == "MISSION_REQUEST_LIST":
        return RequestList(getattr(m, "mission_type", 0))
    if t == "MISSION_CLEAR_ALL":
        return ClearAll(getattr(m, "mission_type", 0))
    return None


def encode_message(mavconn: Any, msg: Message, target: tuple[int, int]) -> Any:
    """A protocol value as a pymavlink message addressed to ``target`` (system, component)."""
    ts, tc = target
    m = mavconn.mav
    if isinstance(msg, Count):
        return m.mission_count_encode(ts, tc, msg.count, msg.mission_type)
    if isinstance(msg, Request):
        return (m.mission_request_encode if msg.legacy else m.mission_request_int_encode)(
            ts, tc, msg.seq, msg.mission_type
        )
    if isinstance(msg, ItemInt):
        i = msg.item
        return m.mission_item_int_encode(ts, tc, *i.wire())
    if isinstance(msg, Ack):
        return m.mission_ack_encode(ts, tc, msg.result, msg.mission_type)
    if isinstance(msg, RequestList):
        return m.mission_request_list_encode(ts, tc, msg.mission_type)
    return m.mission_clear_all_encode(ts, tc, msg.mission_type)


def send_message(mavconn: Any, msg: Message, target: tuple[int, int]) -> None:
    """Send a protocol value through a pymavlink connection to ``target`` (system, component)."""
    mavconn.mav.send(encode_message(mavconn, msg, target))


class Link:
    """A ground-station connection in pymavlink's vocabulary (udp:, udpin:, udpout:, tcp:, tcpin:,
    serial paths), MAVLink 2, with our HEARTBEAT at 1 Hz while open."""

    def __init__(self, url: str, *, baud: int = 57600, key: bytes | None = None) -> None:
        os.environ.setdefault("MAVLINK20", "1")
        try:
            self.conn = mavutil.mavlink_connection(
                url,
                baud=baud,
                source_system=GCS_SYSTEM,
                source_component=GCS_COMPONENT,
                dialect="ardupilotmega",
                autoreconnect=False,
            )
        except Exception as exc:  # pymavlink raises bare OSErrors and SerialExceptions alike
            raise LinkError(f"cannot open {url}: {exc}") from None
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()

    def _heartbeat(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                try:
                    self.conn.mav.heartbeat_send(
                        mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE
                    )
                except OSError:
                    pass  # udpin without a peer yet: nothing to send to
            self._stop.wait(1.0)

    def send(self, msg: Message, target: tuple[int, int]) -> None:
        with self._lock:
            send_message(self.conn, msg, target)

    def send_raw(self, fn: str, *args: Any) -> None:
        """Send any pymavlink message by its ``*_send`` method name."""
        with self._lock:
            getattr(self.conn.mav, fn)(*args)

    def recv(self, timeout_s: float) -> Any:
        """The next message within ``timeout_s`` seconds, or None."""
        return self.conn.recv_match(blocking=True, timeout=max(0.0, timeout_s))

    def find_vehicle(self, timeout_s: float, system: int | None = None, component: int | None = None) -> Vehicle:
        """Wait for an autopilot's HEARTBEAT (other ground stations ignored)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = self.recv(min(0.2, end - time.monotonic()))
            if m is None or m.get_type() != "HEARTBEAT":
                continue
            if m.autopilot == mav.MAV_AUTOPILOT_INVALID or m.type == mav.MAV_TYPE_GCS:
                continue
            src_s, src_c = m.get_srcSystem(), m.get_srcComponent()
            if (system is None or src_s == system) and (component is None or src_c == component):
                return Vehicle(src_s, src_c, m.autopilot, m.type)
        who = (
            ""
            if system is None
            else f" (system {system}" + ("" if component is None else f", component {component}") + ")"
        )
        raise LinkError(f"no autopilot heartbeat within {timeout_s:g} s{who}")

    def close(self) -> None:
        self._stop.set()
        self._beat.join(2.0)
        self.conn.close()

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
