"""A list of mission items as arrays of their fields, for checks that look at every item at once."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from .items import MissionItem, has_location

__all__ = ["ItemColumns", "among", "on_earth"]


def on_earth(lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
    """Whether each (lat, lon) is a position: within [-90, 90] and [-180, 180] degrees."""
    on: np.ndarray = (-90.0 <= lat_deg) & (lat_deg <= 90.0) & (-180.0 <= lon_deg) & (lon_deg <= 180.0)
    return on


def among(values: np.ndarray, wanted: Collection[int]) -> np.ndarray:
    """Whether each of ``values`` is one of the few ``wanted`` (np.isin would load numpy.ma)."""
    out = np.zeros(len(values), dtype=bool)
    for w in wanted:
        out |= values == int(w)
    return out


@dataclass(frozen=True, slots=True)
class ItemColumns:
    """The fields of a list of items as arrays: every check looks at all the items at once."""

    seq: np.ndarray
    frame: np.ndarray
    command: np.ndarray
    param1: np.ndarray
    param2: np.ndarray
    x: np.ndarray  # degE7, as float64 (exact)
    y: np.ndarray
    z: np.ndarray
    mission_type: np.ndarray
    located: np.ndarray  # has_position of each

    @classmethod
    def of(cls, items: tuple[MissionItem, ...]) -> ItemColumns:
        w = np.array([it.wire() for it in items], dtype=float).reshape(-1, 13)  # MAVLink's order
        seq, frame, command, mission_type = (w[:, k].astype(np.int64) for k in (0, 1, 2, 12))
        located = among(command, [c for c in set(command.tolist()) if has_location(c)])
        return cls(seq, frame, command, w[:, 5], w[:, 6], w[:, 9], w[:, 10], w[:, 11], mission_type, located)

    def where(self, commands: Collection[int]) -> np.ndarray:
        """Whether each item's command is one of ``commands``."""
        return among(self.command, commands)
