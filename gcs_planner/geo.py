"""Local ENU metres <-> WGS84 latitude/longitude through a local azimuthal-equidistant projection."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = ["LocalFrame"]


@lru_cache(maxsize=16)
def _transformers(lat_deg: float, lon_deg: float) -> tuple[Any, Any]:
    """(local -> WGS84, WGS84 -> local) for a frame at the origin; pyproj loads on first use.

    The pipelines pyproj derives from the aeqd CRS and EPSG:4326 (always_xy), given as such: the
    same operations, without the 30 ms search of PROJ's database for them.
    """
    from pyproj import Transformer  # a tenth of a second to import: only commands with lat/lon pay it

    aeqd = f"+proj=aeqd +lat_0={lat_deg!r} +lon_0={lon_deg!r} +x_0=0 +y_0=0 +ellps=WGS84"
    return (
        Transformer.from_pipeline(f"+proj=pipeline +step +inv {aeqd} +step +proj=unitconvert +xy_in=rad +xy_out=deg"),
        Transformer.from_pipeline(f"+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step {aeqd}"),
    )


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """A local tangent frame at ``origin`` (x east, y north, metres), altitudes AMSL in metres.

    The projection is pyproj's azimuthal equidistant centred on the origin on the WGS84
    ellipsoid: distances and bearings from the origin are exact, and the round trip is exact to
    well below a millimetre over a field's extent.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"lat_deg must be within [-90, 90], got {self.lat_deg!r}")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"lon_deg must be within [-180, 180], got {self.lon_deg!r}")

    def to_geo(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) east/north metres -> (N, 2) latitude/longitude degrees."""
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        lon, lat = _transformers(self.lat_deg, self.lon_deg)[0].transform(pts[:, 0], pts[:, 1])
        return np.column_stack((lat, lon))

    def to_local(self, latlon: np.ndarray) -> np.ndarray:
        """(N, 2) latitude/longitude degrees -> (N, 2) east/north metres."""
        pts = np.asarray(latlon, dtype=float).reshape(-1, 2)
        x, y = _transformers(self.lat_deg, self.lon_deg)[1].transform(pts[:, 1], pts[:, 0])
        return np.column_stack((x, y))
