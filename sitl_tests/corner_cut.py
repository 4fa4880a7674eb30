"""How far inside a densified arc ArduCopter flies: full circles of several radii, chord tolerances and
speeds in one mission, flown on SITL and on the project's flight model, compared circle by circle::

    ARDUPILOT_SITL=.../arducopter python -m sitl_tests.corner_cut [--speedup 10] [--model-only]

Each circle is the project's own densification (``arc_waypoints``: the circumscribed polygon) entered
and left on a tangent leg. "inside" is the least distance from the flown track to the centre minus
R over the whole circle; "steady" leaves out the first and last 45 degrees (entry and exit).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_planner.core.segments import Arc
from gcs_planner.formats.waypoints import dump_waypoints
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel
from gcs_planner.mission.bundle import MissionBundle
from gcs_planner.mission.densify import arc_waypoints
from gcs_planner.mission.items import Cmd, Frame, MissionItem, item
from gcs_planner.mission.profiles import PROFILES

HOME = (30.5728, 114.3546, 24.0)
SPACING_M = 30.0


@dataclass(frozen=True, slots=True)
class Circle:
    radius_m: float
    chord_tol_m: float
    speed_m_s: float

    def leg_m(self) -> float:
        """Leg length of the circumscribed polygon (``densify``): 2 R tan(d / 2)."""
        d = 2.0 * math.acos(self.radius_m / (self.radius_m + self.chord_tol_m))
        n = math.ceil(2.0 * math.pi / d - 1e-9)
        return 2.0 * self.radius_m * math.tan(math.pi / n)


CIRCLES = tuple(Circle(r, tol, 4.0) for r in (2.0, 3.0, 4.0) for tol in (0.05, 0.1, 0.2, 0.4)) + (
    Circle(2.0, 0.1, 2.0),
    Circle(2.0, 0.1, 8.0),
    Circle(4.0, 0.1, 2.0),
    Circle(4.0, 0.1, 8.0),
)


def centre(k: int) -> tuple[float, float]:
    return (SPACING_M * (k + 1), 0.0)  # home (0, 0) away from every circle


def circle_items(circles: tuple[Circle, ...], frame: LocalFrame, alt_m: float = 3.0) -> list[MissionItem]:
    """Take-off, then per circle: speed, a tangent approach, the densified circle (CCW), a tangent exit;
    then home round the circles."""
    pts: list[tuple[int, float | None, tuple[float, float] | None]] = []  # command, speed, point
    for k, c in enumerate(circles):
        cx, cy = centre(k)
        pts.append((Cmd.DO_CHANGE_SPEED, c.speed_m_s, None))
        pts.append((Cmd.NAV_WAYPOINT, None, (cx - 10.0, cy - c.radius_m)))
        pts.append((Cmd.NAV_WAYPOINT, None, (cx, cy - c.radius_m)))
        arc = Arc((cx, cy), c.radius_m, -math.pi / 2, 2.0 * math.pi)
        pts += [(Cmd.NAV_WAYPOINT, None, p) for p in arc_waypoints(arc, c.chord_tol_m)]
        pts.append((Cmd.NAV_WAYPOINT, None, (cx + 10.0, cy - c.radius_m)))
    last = centre(len(circles) - 1)[0] + 10.0
    pts += [(Cmd.NAV_WAYPOINT, None, (last, 40.0)), (Cmd.NAV_WAYPOINT, None, (0.0, 40.0))]  # home clear of them
    xy = np.array([p for _, _, p in pts if p is not None])
    ll = iter(frame.to_geo(xy))
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=round(HOME[0] * 1e7), y=round(HOME[1] * 1e7), z=HOME[2])
    items = [home, item(1, Cmd.NAV_TAKEOFF, z=alt_m)]
    for cmd, speed, _ in pts:
        seq = len(items)
        if cmd == Cmd.DO_CHANGE_SPEED:
            items.append(item(seq, cmd, frame=Frame.MISSION, params=(1.0, float(speed or 0), -1.0, 0.0)))
        else:
            lat, lon = next(ll)
            items.append(item(seq, cmd, x=round(lat * 1e7), y=round(lon * 1e7), z=alt_m))
    items.append(item(len(items), Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION))
    return items


def measure(xy: np.ndarray, circles: tuple[Circle, ...]) -> list[tuple[float, float]]:
    """(inside, steady) per circle: min(distance to centre) - R, overall and away from entry/exit."""
    out = []
    for k, c in enumerate(circles):
        d = xy - np.array(centre(k))
        r = np.hypot(d[:, 0], d[:, 1])
        near = np.abs(r - c.radius_m) < 0.5 * c.radius_m
        ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]) + math.pi / 2) % 360.0  # 0 at the tangent point
        steady = near & (ang > 45.0) & (ang < 315.0)
        out.append((float((r[near] - c.radius_m).min()), float((r[steady] - c.radius_m).min())))
    return out


def fly_model(items: list[MissionItem], frame: LocalFrame) -> tuple[np.ndarray, np.ndarray]:
    """The project's flight model over the items: (track xy in ``frame``, ground speed)."""
    fm = FlightModel(frame, 4.0, 8.0)
    fm.load(items, 1)
    fm.armed = fm.running = True
    while fm.running and fm.t < 20000:
        fm.step(0.05)
    return np.array([[p.x_m, p.y_m] for p in fm.track]), np.array([p.speed_m_s for p in fm.track])


def speeds_on(xy: np.ndarray, v: np.ndarray, circles: tuple[Circle, ...]) -> list[float]:
    out = []
    for k, c in enumerate(circles):
        r = np.hypot(*(xy - np.array(centre(k))).T)
        out.append(float(np.median(v[np.abs(r - c.radius_m) < 0.15])))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--model-only", action="store_true")
    a = ap.parse_args(argv)
    frame = LocalFrame(*HOME)
    items = circle_items(CIRCLES, frame)
    mxy, mv = fly_model(items, frame)
    model, model_v = measure(mxy, CIRCLES), speeds_on(mxy, mv, CIRCLES)
    sitl: list[tuple[float, float]] = [(math.nan, math.nan)] * len(CIRCLES)
    sitl_v = [math.nan] * len(CIRCLES)
    if not a.model_only:
        from sitl_tests.ardupilot import fly_uploaded_mission, gcs, run_sitl

        path = Path(tempfile.mkdtemp(prefix="gcs-circles-")) / "circles.waypoints"
        bundle = MissionBundle(PROFILES["ardupilot"], *HOME, 4.0, tuple(items))
        path.write_text(dump_waypoints(bundle), encoding="utf-8")
        with run_sitl(os.environ["ARDUPILOT_SITL"], HOME, a.speedup) as s:
            up = gcs("upload", str(path), "--port", s.url, "--wait", "60", "--autopilot", "ardupilot", "--force")
            if up.returncode != 0:
                print(up.stdout, up.stderr)
                return 1
            flight = fly_uploaded_mission(s.url, timeout_s=1800)
        print("params", flight.params)
        track = flight.track()
        sxy = frame.to_local(track.latlon)
        sitl, sitl_v = measure(sxy, CIRCLES), speeds_on(sxy, track.speed_m_s, CIRCLES)
    print(
        "| R m | chord tol m | leg m | speed m/s | SITL speed on arc | SITL inside m | SITL steady m "
        "| model speed | model inside m | model steady m |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for c, (si, ss), sv, (mi, ms), v in zip(CIRCLES, sitl, sitl_v, model, model_v):
        print(
            f"| {c.radius_m:g} | {c.chord_tol_m:g} | {c.leg_m():.2f} | {c.speed_m_s:g} | {sv:.2f} | {si:+.3f} "
            f"| {ss:+.3f} | {v:.2f} | {mi:+.3f} | {ms:+.3f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
