"""The only pymavlink socket code: connections, heartbeat, per-sender parsing, signing, conversion."""

from __future__ import annotations

import hashlib
import os
import select
import sys
import threading
import time
from collections import deque
from typing import Any

from pymavlink import mavutil

from ..errors import InputError, LinkError
from ..mission.items import Frame, MissionItem, has_location
from .messages import (
    Ack,
    AutopilotVersion,
    ClearAll,
    CommandAck,
    CommandLong,
    Count,
    Heartbeat,
    Inbound,
    ItemInt,
    ItemReached,
    Message,
    MissionCurrent,
    ParamRequestRead,
    ParamSet,
    ParamValue,
    Position,
    Received,
    Request,
    RequestList,
    StatusText,
)
from .session import Vehicle, find_vehicle

__all__ = [
    "Link",
    "Vehicle",
    "open_connection",
    "signing_key",
    "to_message",
    "to_received",
    "encode_message",
    "DatagramParsers",
]

mav = mavutil.mavlink
GCS_SYSTEM, GCS_COMPONENT = 255, mav.MAV_COMP_ID_MISSIONPLANNER
_MAVLINK1_MAGIC = 0xFE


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


def _float_item_to_int(m: Any) -> MissionItem:
    """A legacy MISSION_ITEM (x/y in degrees as float) as the MISSION_ITEM_INT record."""
    located = has_location(m.command) and m.frame != Frame.MISSION
    x, y = (round(m.x * 1e7), round(m.y * 1e7)) if located else (round(m.x), round(m.y))
    return _item(m, x, y)


def _item(m: Any, x: int, y: int) -> MissionItem:
    return MissionItem(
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
        x,
        y,
        m.z,
        getattr(m, "mission_type", 0),
    )


def to_message(m: Any) -> Inbound | None:
    """A pymavlink message as a protocol value (None for anything the link does not deal in)."""
    t = m.get_type()
    mt = getattr(m, "mission_type", 0)
    if t == "MISSION_COUNT":
        return Count(m.count, mt, getattr(m, "opaque_id", 0))
    if t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        return Request(m.seq, mt, legacy=t == "MISSION_REQUEST")
    if t == "MISSION_ITEM_INT":
        return ItemInt(_item(m, m.x, m.y))
    if t == "MISSION_ITEM":
        return ItemInt(_float_item_to_int(m), as_float=True)
    if t == "MISSION_ACK":
        return Ack(m.type, mt, getattr(m, "opaque_id", 0))
    if t == "MISSION_REQUEST_LIST":
        return RequestList(mt)
    if t == "MISSION_CLEAR_ALL":
        return ClearAll(mt)
    if t == "HEARTBEAT":
        return Heartbeat(m.type, m.autopilot, m.base_mode, m.custom_mode)
    if t == "STATUSTEXT":
        return StatusText(m.text)
    if t == "AUTOPILOT_VERSION":
        return AutopilotVersion(m.capabilities)
    if t == "COMMAND_ACK":
        return CommandAck(m.command, m.result)
    if t == "COMMAND_LONG":
        return CommandLong(m.command, (m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7))
    if t == "MISSION_ITEM_REACHED":
        return ItemReached(m.seq)
    if t == "MISSION_CURRENT":
        return MissionCurrent(m.seq)
    if t == "GLOBAL_POSITION_INT":
        return Position(m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1000.0)
    if t == "PARAM_VALUE":
        return ParamValue(_name(m.param_id), m.param_value, m.param_type, m.param_count, m.param_index)
    if t == "PARAM_SET":
        return ParamSet(_name(m.param_id), m.param_value, m.param_type)
    if t == "PARAM_REQUEST_READ":
        return ParamRequestRead(_name(m.param_id))
    return None


def _name(param_id: str | bytes) -> str:
    """A parameter's name from its 16-character, NUL-padded field."""
    text = param_id.decode("ascii", "replace") if isinstance(param_id, bytes) else param_id
    return text.split("\x00", 1)[0]


def to_received(m: Any) -> Received | None:
    """A pymavlink message with who sent it, whom it was for, and its MAVLink version."""
    msg = to_message(m)
    if msg is None:
        return None
    ts, tc = getattr(m, "target_system", None), getattr(m, "target_component", None)
    target = None if ts is None else (ts, tc if tc is not None else 0)
    v1 = m.get_msgbuf()[:1] == bytes([_MAVLINK1_MAGIC])
    return Received(msg, (m.get_srcSystem(), m.get_srcComponent()), target, v1)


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
        if msg.as_float:
            located = has_location(i.command) and i.frame != Frame.MISSION
            fields = list(i.wire())
            fields[9], fields[10] = (i.x / 1e7, i.y / 1e7) if located else (float(i.x), float(i.y))
            return m.mission_item_encode(ts, tc, *fields)
        return m.mission_item_int_encode(ts, tc, *i.wire())
    if isinstance(msg, Ack):
        return m.mission_ack_encode(ts, tc, msg.result, msg.mission_type)
    if isinstance(msg, RequestList):
        return m.mission_request_list_encode(ts, tc, msg.mission_type)
    if isinstance(msg, CommandLong):
        return m.command_long_encode(ts, tc, msg.command, 0, *msg.params)
    if isinstance(msg, ParamSet):
        return m.param_set_encode(ts, tc, msg.name.encode("ascii"), msg.value, msg.param_type)
    if isinstance(msg, ParamRequestRead):
        return m.param_request_read_encode(ts, tc, msg.name.encode("ascii"), -1)
    if isinstance(msg, ParamValue):
        return m.param_value_encode(msg.name.encode("ascii"), msg.value, msg.param_type, msg.count, msg.index)
    return m.mission_clear_all_encode(ts, tc, msg.mission_type)


class DatagramParsers:
    """One MAVLink parser per UDP sender: a partial or corrupt datagram from one peer cannot spoil
    the next message of another (pymavlink keeps a single parse buffer for the whole socket)."""

    def __init__(self, key: bytes | None = None, dialect: Any = None) -> None:
        if dialect is None:
            from pymavlink.dialects.v20 import ardupilotmega

            dialect = ardupilotmega
        self.dialect = dialect
        self.key = key
        self._parsers: dict[Any, Any] = {}

    def parse(self, data: bytes, sender: Any) -> list[Any]:
        p = self._parsers.get(sender)
        if p is None:
            p = self.dialect.MAVLink(None, GCS_SYSTEM, GCS_COMPONENT)
            p.robust_parsing = True
            if self.key is not None:
                p.signing.secret_key = self.key
                p.signing.sign_outgoing = False
            self._parsers[sender] = p
        try:
            got = p.parse_buffer(data) or []
        except self.dialect.MAVError:
            return []
        return [m for m in got if m.get_type() != "BAD_DATA"]


def open_connection(url: str, **options: Any) -> Any:
    """pymavlink's MAVLink 2 connection for ``url`` (ardupilotmega dialect); one it cannot open is a
    LinkError naming it."""
    os.environ.setdefault("MAVLINK20", "1")
    try:
        return mavutil.mavlink_connection(url, dialect="ardupilotmega", **options)
    except Exception as exc:  # pymavlink raises bare OSErrors and SerialExceptions alike
        raise LinkError(f"cannot open {url}: {exc}") from None


class Link:
    """A ground-station connection in pymavlink's vocabulary (udp:, udpin:, udpout:, tcp:, tcpin:,
    serial paths), MAVLink 2, with our HEARTBEAT at 1 Hz while open. It is a ``session.Transport``."""

    def __init__(self, url: str, *, baud: int = 57600, key: bytes | None = None) -> None:
        self.conn = open_connection(
            url, baud=baud, source_system=GCS_SYSTEM, source_component=GCS_COMPONENT, autoreconnect=False
        )
        self.us = (GCS_SYSTEM, GCS_COMPONENT)
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True)
        self._udp = isinstance(self.conn, mavutil.mavudp)
        self._server = self._udp and bool(getattr(self.conn, "udp_server", False))
        self._parsers = DatagramParsers(key, sys.modules[type(self.conn.mav).__module__])
        self._queue: deque[tuple[Any, Any]] = deque()
        self._address: dict[tuple[int, int], Any] = {}  # (system, component) -> UDP address last heard from
        self._chosen = False
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()

    # -- Transport -------------------------------------------------------------------------------
    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        time.sleep(seconds)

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

    def talk_only_to(self, vehicle: Vehicle) -> None:
        """On a listening UDP port, send only to the chosen vehicle's address from now on."""
        addr = self._address.get(vehicle.target)
        if self._server and addr is not None:
            with self._lock:
                self.conn.clients = {addr}
                self._chosen = True

    def send(self, msg: Message, target: tuple[int, int], mavlink1: bool = False) -> None:
        with self._lock:
            self.conn.mav.send(encode_message(self.conn, msg, target), force_mavlink1=mavlink1)

    def send_raw(self, fn: str, *args: Any) -> None:
        """Send any pymavlink message by its ``*_send`` method name."""
        with self._lock:
            getattr(self.conn.mav, fn)(*args)

    def _fill(self, timeout_s: float) -> None:
        """Read what arrives within ``timeout_s`` into the queue, each UDP sender parsed on its own."""
        if not self._udp:
            m = self.conn.recv_match(blocking=True, timeout=max(0.0, timeout_s))
            if m is not None and m.get_type() != "BAD_DATA":
                self._queue.append((m, None))
            return
        sock = self.conn.port
        ready, _, _ = select.select([sock], [], [], max(0.0, timeout_s))
        while ready:
            try:
                data, addr = sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break  # ICMP port unreachable on udpout before the vehicle listens
            if self._server and not self._chosen and addr not in self.conn.clients:
                with self._lock:
                    self.conn.clients.add(addr)  # until a vehicle is chosen, our heartbeat goes to every peer
            for m in self._parsers.parse(data, addr):
                self._address[(m.get_srcSystem(), m.get_srcComponent())] = addr
                self._queue.append((m, addr))

    def recv(self, timeout_s: float) -> Any:
        """The next pymavlink message within ``timeout_s`` seconds, or None."""
        end = time.monotonic() + timeout_s
        while not self._queue:
            left = end - time.monotonic()
            self._fill(left)
            if left <= 0:
                break
        return self._queue.popleft()[0] if self._queue else None

    def receive(self, timeout_s: float) -> Received | None:
        """The next message the session deals in, within ``timeout_s`` seconds, or None."""
        end = time.monotonic() + timeout_s
        while True:
            m = self.recv(max(0.0, end - time.monotonic()))
            if m is None:
                return None
            rx = to_received(m)
            if rx is not None:
                return rx
            if time.monotonic() >= end:
                return None

    def find_vehicle(
        self, timeout_s: float, system: int | None = None, component: int | None = None, settle_s: float = 1.2
    ) -> Vehicle:
        """The one autopilot on the link (see ``session.find_vehicle``)."""
        v = find_vehicle(self, timeout_s, system, component, settle_s)
        self.talk_only_to(v)
        return v

    def close(self) -> None:
        self._stop.set()
        self._beat.join(2.0)
        self.conn.close()

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
