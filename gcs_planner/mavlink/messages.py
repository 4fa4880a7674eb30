"""The MAVLink messages the link deals in, as plain values: what the sans-I/O state machines take and give."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from ..mission.items import MissionItem

__all__ = [
    "Count",
    "Request",
    "ItemInt",
    "Ack",
    "RequestList",
    "ClearAll",
    "CommandLong",
    "Heartbeat",
    "StatusText",
    "AutopilotVersion",
    "CommandAck",
    "ItemReached",
    "MissionCurrent",
    "Position",
    "ParamSet",
    "ParamRequestRead",
    "ParamValue",
    "Message",
    "Inbound",
    "Received",
    "MissionResult",
    "Capability",
    "MavType",
    "Autopilot",
    "RESULT_TEXT",
]


@dataclass(frozen=True, slots=True)
class Count:
    """MISSION_COUNT."""

    count: int
    mission_type: int
    opaque_id: int = 0


@dataclass(frozen=True, slots=True)
class Request:
    """MISSION_REQUEST_INT, or the legacy MISSION_REQUEST when ``legacy`` (ArduPilot asks that way)."""

    seq: int
    mission_type: int
    legacy: bool = False


@dataclass(frozen=True, slots=True)
class ItemInt:
    """MISSION_ITEM_INT; ``as_float``: sent or received as the legacy float MISSION_ITEM (x/y in degrees
    as float32, so positions lose precision beyond about 1e-7 of their value)."""

    item: MissionItem
    as_float: bool = False


@dataclass(frozen=True, slots=True)
class Ack:
    """MISSION_ACK."""

    result: int
    mission_type: int
    opaque_id: int = 0


@dataclass(frozen=True, slots=True)
class RequestList:
    """MISSION_REQUEST_LIST."""

    mission_type: int


@dataclass(frozen=True, slots=True)
class ClearAll:
    """MISSION_CLEAR_ALL."""

    mission_type: int


@dataclass(frozen=True, slots=True)
class CommandLong:
    """COMMAND_LONG (confirmation 0)."""

    command: int
    params: tuple[float, float, float, float, float, float, float] = (0.0,) * 7


@dataclass(frozen=True, slots=True)
class Heartbeat:
    """HEARTBEAT: what the sender is (MAV_TYPE), which autopilot, and its mode flags."""

    vehicle_type: int
    autopilot: int
    base_mode: int = 0
    custom_mode: int = 0


@dataclass(frozen=True, slots=True)
class StatusText:
    """STATUSTEXT."""

    text: str


@dataclass(frozen=True, slots=True)
class AutopilotVersion:
    """AUTOPILOT_VERSION: the MAV_PROTOCOL_CAPABILITY bits."""

    capabilities: int


@dataclass(frozen=True, slots=True)
class CommandAck:
    """COMMAND_ACK."""

    command: int
    result: int


@dataclass(frozen=True, slots=True)
class ItemReached:
    """MISSION_ITEM_REACHED."""

    seq: int


@dataclass(frozen=True, slots=True)
class MissionCurrent:
    """MISSION_CURRENT: the item the vehicle is flying to (or was, when it left AUTO)."""

    seq: int


@dataclass(frozen=True, slots=True)
class Position:
    """GLOBAL_POSITION_INT, the horizontal part (degrees), and the height above home when known."""

    lat_deg: float
    lon_deg: float
    alt_rel_m: float | None = None


@dataclass(frozen=True, slots=True)
class ParamSet:
    """PARAM_SET: ``value`` as a float (ArduPilot's C-cast encoding), ``param_type`` a MAV_PARAM_TYPE."""

    name: str
    value: float
    param_type: int


@dataclass(frozen=True, slots=True)
class ParamRequestRead:
    """PARAM_REQUEST_READ by name (param_index -1)."""

    name: str


@dataclass(frozen=True, slots=True)
class ParamValue:
    """PARAM_VALUE: a parameter's value as the vehicle holds it."""

    name: str
    value: float
    param_type: int
    count: int = 0
    index: int = 0


Message = (
    Count | Request | ItemInt | Ack | RequestList | ClearAll | CommandLong | ParamSet | ParamRequestRead | ParamValue
)
Inbound = Message | Heartbeat | StatusText | AutopilotVersion | CommandAck | ItemReached | MissionCurrent | Position


@dataclass(frozen=True, slots=True)
class Received:
    """A message as it arrived: who sent it, whom it was for (None: no target fields), and whether it
    came as MAVLink 1 (no extension fields: no mission_type)."""

    msg: Inbound
    src: tuple[int, int]
    target: tuple[int, int] | None = None
    mavlink1: bool = False

    def for_us(self, vehicle: tuple[int, int], us: tuple[int, int]) -> bool:
        """From ``vehicle`` (system and component) and addressed to ``us`` or broadcast (0)."""
        if self.src != vehicle:
            return False
        if self.target is None:
            return True
        ts, tc = self.target
        return ts in (0, us[0]) and tc in (0, us[1])


class MissionResult(IntEnum):
    """MAV_MISSION_RESULT."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


class Capability(IntEnum):
    """MAV_PROTOCOL_CAPABILITY bits that decide what the uploader may send."""

    MISSION_FLOAT = 1
    MISSION_INT = 4
    MISSION_FENCE = 16384
    MISSION_RALLY = 32768


class MavType(IntEnum):
    """MAV_TYPE values of things on a link that are not vehicles (never taken as the autopilot)."""

    ANTENNA_TRACKER = 5
    GCS = 6
    ONBOARD_CONTROLLER = 18
    GIMBAL = 26
    ADSB = 27
    CAMERA = 30
    CHARGING_STATION = 31
    FLARM = 32
    SERVO = 33
    ODID = 34
    BATTERY = 36
    PARACHUTE = 37
    LOG = 38
    OSD = 39
    IMU = 40
    GPS = 41
    WINCH = 42


class Autopilot(IntEnum):
    """MAV_AUTOPILOT values."""

    GENERIC = 0
    ARDUPILOTMEGA = 3
    INVALID = 8
    PX4 = 12


RESULT_TEXT = {
    MissionResult.ACCEPTED: "accepted",
    MissionResult.ERROR: "generic error",
    MissionResult.UNSUPPORTED_FRAME: "a coordinate frame is not supported",
    MissionResult.UNSUPPORTED: "a command is not supported",
    MissionResult.NO_SPACE: "no space for that many items",
    MissionResult.INVALID: "an item is invalid",
    MissionResult.INVALID_PARAM1: "param1 is invalid",
    MissionResult.INVALID_PARAM2: "param2 is invalid",
    MissionResult.INVALID_PARAM3: "param3 is invalid",
    MissionResult.INVALID_PARAM4: "param4 is invalid",
    MissionResult.INVALID_PARAM5_X: "x / param5 is invalid",
    MissionResult.INVALID_PARAM6_Y: "y / param6 is invalid",
    MissionResult.INVALID_PARAM7: "z / param7 is invalid",
    MissionResult.INVALID_SEQUENCE: "an item arrived out of sequence",
    MissionResult.DENIED: "the vehicle denies the transfer (another ground station busy with it?)",
    MissionResult.OPERATION_CANCELLED: "the transfer was cancelled",
}
