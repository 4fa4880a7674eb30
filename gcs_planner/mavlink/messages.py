"""The mission-protocol messages as plain values: what the sans-I/O state machines take and give."""

from __future__ import annotations

from dataclasses import dataclass

from ..mission.items import MissionItem

__all__ = ["Count", "Request", "ItemInt", "Ack", "RequestList", "ClearAll", "Message", "Result", "RESULT_TEXT"]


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
    """MISSION_ITEM_INT."""

    item: MissionItem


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


Message = Count | Request | ItemInt | Ack | RequestList | ClearAll


class Result:
    """MAV_MISSION_RESULT."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


RESULT_TEXT = {
    0: "accepted",
    1: "generic error",
    2: "a coordinate frame is not supported",
    3: "a command is not supported",
    4: "no space for that many items",
    5: "an item is invalid",
    6: "param1 is invalid",
    7: "param2 is invalid",
    8: "param3 is invalid",
    9: "param4 is invalid",
    10: "x / param5 is invalid",
    11: "y / param6 is invalid",
    12: "z / param7 is invalid",
    13: "an item arrived out of sequence",
    14: "the vehicle denies the transfer (is it armed or busy?)",
    15: "the transfer was cancelled",
}
