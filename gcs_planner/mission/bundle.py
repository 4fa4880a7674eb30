"""A mission as the autopilot sees it: the three item lists, home, and the profile they are for."""

from __future__ import annotations

from dataclasses import dataclass

from .items import MissionItem
from .profiles import AutopilotProfile

__all__ = ["MissionBundle"]


@dataclass(frozen=True, slots=True)
class MissionBundle:
    """Mission, fence and rally items for one autopilot profile, with the planned home (AMSL)."""

    profile: AutopilotProfile
    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float
    cruise_speed_m_s: float
    mission: tuple[MissionItem, ...]
    fence: tuple[MissionItem, ...] = ()
    rally: tuple[MissionItem, ...] = ()

    @property
    def flight_items(self) -> tuple[MissionItem, ...]:
        """The mission without ArduPilot's home item."""
        return self.mission[1:] if self.profile.home_at_seq0 and self.mission else self.mission
