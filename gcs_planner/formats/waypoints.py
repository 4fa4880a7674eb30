"""QGC WPL 110 .waypoints files: tab separated, 12 columns, row 0 is home."""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import InputError
from ..mission.bundle import MissionBundle
from ..mission.items import Cmd, Frame, MissionItem, item
from ..mission.profiles import AutopilotProfile

__all__ = ["dump_waypoints", "load_waypoints"]

HEADER = "QGC WPL 110"


def _f(v: float) -> str:
    return "nan" if math.isnan(v) else repr(float(v))


def _row(it: MissionItem) -> str:
    if it.frame == Frame.MISSION:
        lat, lon = str(it.x), str(it.y)
    else:
        lat, lon = f"{it.x / 1e7:.8f}", f"{it.y / 1e7:.8f}"  # 1e-8 degrees: finer than degE7
    cols = [
        str(it.seq),
        str(it.current),
        str(it.frame),
        str(it.command),
        _f(it.param1),
        _f(it.param2),
        _f(it.param3),
        _f(it.param4),
        lat,
        lon,
        _f(it.z),
        str(it.autocontinue),
    ]
    return "\t".join(cols)


def dump_waypoints(bundle: MissionBundle) -> str:
    """The mission as WPL 110. ArduPilot's item 0 is home already; for PX4 (and for an empty
    mission, as downloaded from a vehicle that holds none) a home row is added, so the file loads back."""
    rows = list(bundle.mission)
    if not bundle.profile.home_at_seq0 or not rows:
        home = item(
            0,
            Cmd.NAV_WAYPOINT,
            frame=Frame.GLOBAL,
            x=round(bundle.home_lat_deg * 1e7),
            y=round(bundle.home_lon_deg * 1e7),
            z=bundle.home_alt_m,
        )
        rows = [home] + [replace(r, seq=r.seq + 1) for r in rows] if not bundle.profile.home_at_seq0 else [home]
    return "\n".join([HEADER, *(_row(r) for r in rows)]) + "\n"


def load_waypoints(text: str, profile: AutopilotProfile, source: str = "<waypoints>") -> MissionBundle:
    """Read WPL 110; row 0 is home (kept as item 0 for ArduPilot, dropped for PX4)."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines or lines[0].strip() != HEADER:
        raise InputError(source, "line 1", f"expected the header {HEADER!r}")
    rows: list[MissionItem] = []
    for n, line in enumerate(lines[1:], start=2):
        cols = line.split()
        if len(cols) != 12:
            raise InputError(source, f"line {n}", f"expected 12 tab-separated columns, got {len(cols)}")
        try:
            seq, current, frame, command = (int(c) for c in cols[:4])
            p = [float(c) for c in cols[4:11]]
            auto = int(cols[11])
        except ValueError:
            raise InputError(source, f"line {n}", "expected integers and numbers in the 12 columns") from None
        if seq != len(rows):
            raise InputError(source, f"line {n}", f"expected sequence number {len(rows)}, got {seq}")
        if frame == Frame.MISSION:
            x, y = int(p[4]), int(p[5])
        else:
            x, y = round(p[4] * 1e7), round(p[5] * 1e7)
        it = item(seq, command, frame=frame, params=(p[0], p[1], p[2], p[3]), x=x, y=y, z=p[6], current=current)
        rows.append(replace(it, autocontinue=auto))
    if not rows:
        raise InputError(source, "line 2", "expected a home row")
    home = rows[0]
    if not (-90.0 <= home.lat_deg <= 90.0 and -180.0 <= home.lon_deg <= 180.0):
        where = f"lat {home.lat_deg:.7f}, lon {home.lon_deg:.7f}"
        raise InputError(source, "line 2 (home)", f"{where}: expected lat within [-90, 90] and lon within [-180, 180]")
    mission = rows if profile.home_at_seq0 else [replace(r, seq=r.seq - 1) for r in rows[1:]]
    return MissionBundle(profile, home.x / 1e7, home.y / 1e7, home.z, 0.0, tuple(mission))
