"""The named modes a mission file or the command line chooses between, one StrEnum each.

Members compare equal to their strings (``Turning.PAPER == "paper"``), so code and files that
use the plain names keep working; the CLI reuses them as argparse choices.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["Method", "SearchName", "Normalization", "Turning", "SprayMode", "Autopilot", "ArcMode", "MissionEnd"]


class Method(StrEnum):
    """How a pass is bent round its obstacles."""

    IMPROVED = "improved"
    TRADITIONAL = "traditional"


class SearchName(StrEnum):
    """How the detour sides are chosen."""

    EXACT = "exact"
    GA = "ga"


class Normalization(StrEnum):
    """How length and area are made comparable in the objective."""

    ARCTAN = "arctan"
    RELATIVE = "relative"


class Turning(StrEnum):
    """The turning strategy between passes (``auto``: the fastest that fits)."""

    AUTO = "auto"
    PAPER = "paper"
    SLOW_DOWN = "slow-down"
    BULB = "bulb"


class SprayMode(StrEnum):
    """Spray control along a pass."""

    PASS = "pass"
    SECTION = "section"


class Autopilot(StrEnum):
    """The flight-controller profile a mission is built for."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    GENERIC = "generic"  # a MAV_AUTOPILOT_GENERIC peer, e.g. MAVSDK's MissionRawServer


class ArcMode(StrEnum):
    """How an arc becomes mission items."""

    WAYPOINTS = "waypoints"
    ARC = "arc"


class AltitudeFrame(StrEnum):
    """What the mission's altitudes are measured from."""

    RELATIVE = "relative"  # above home (MAV_FRAME_GLOBAL_RELATIVE_ALT)
    TERRAIN = "terrain"  # above the ground below (MAV_FRAME_GLOBAL_TERRAIN_ALT; ArduPilot with terrain data)


class MissionEnd(StrEnum):
    """The last mission item."""

    RTL = "rtl"
    LAND = "land"
