"""The simulated copter flies legs as ArduCopter does: rest-to-rest S-curves, corners blended inside."""

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.core.segments import Arc
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel
from gcs_planner.mavlink.sim.scurve import SCurve, jerk_ramp_s
from gcs_planner.mission.densify import arc_waypoints
from gcs_planner.mission.items import Cmd, Frame, item
from gcs_planner.pipeline import plan_mission
from gcs_planner.track import flown_clearance

FRAME = LocalFrame(30.5728, 114.3546, 24.0)
RAMP = jerk_ramp_s(1.0)


def test_arducopter_default_jerk_ramp():
    assert RAMP == pytest.approx(0.30, abs=1e-9)  # WPNAV_JERK 1, ATC_INPUT_TC 0.15


@pytest.mark.parametrize("length_m", [0.3, 1.17, 5.0, 40.0])
def test_scurve_goes_from_rest_to_rest_within_its_limits(length_m):
    p = SCurve.plan(length_m, 4.0, 2.5, 1.0, RAMP)
    t = np.linspace(0.0, p.end_s, 2001)
    s, v, a = np.array([p.at(x) for x in t]).T
    assert s[0] == 0.0 and s[-1] == pytest.approx(length_m, abs=1e-9)
    assert v[0] == v[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(s) >= -1e-12) and v.max() <= 4.0 + 1e-9 and np.abs(a).max() <= 2.5 + 1e-9
    assert np.abs(np.diff(a) / np.diff(t)).max() <= 1.0 * 1.02  # jerk limit (grid rounding)
    # the integral of the speed is the distance
    assert np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)) == pytest.approx(length_m, rel=1e-3)


@pytest.mark.parametrize("length_m", [0.3, 5.0, 40.0])
def test_scurve_lookup_is_numpys_interpolation_to_the_bit(length_m):
    # the model's float lookup of the tabulated acceleration phase against np.interp on its grid:
    # seeded times, every grid point and midpoint, and both ends and beyond
    p = SCurve.plan(length_m, 4.0, 2.5, 1.0, RAMP)
    t = np.array(p._t)
    x = np.concatenate(
        [np.random.default_rng(3).uniform(-0.1, t[-1] + 0.1, 500), t, (t[1:] + t[:-1]) / 2, [-1.0, 1e9, np.nan]]
    )
    got = np.array([p._table(float(u)) for u in x]).T
    for k, col in enumerate((p._s, p._v, p._a)):
        assert np.array_equal(got[k], np.interp(x, t, np.array(col)), equal_nan=True)


def test_short_legs_are_flown_slower_than_commanded():
    assert SCurve.plan(40.0, 4.0, 2.5, 1.0, RAMP).peak_m_s == 4.0
    short = SCurve.plan(1.17, 4.0, 2.5, 1.0, RAMP)  # a 2 m arc densified at 0.1 m
    assert 0.4 < short.peak_m_s < 1.0


def wp(seq, x, y, alt=3.0):
    ((lat, lon),) = FRAME.to_geo(np.array([[x, y]]))
    return item(seq, Cmd.NAV_WAYPOINT, x=round(lat * 1e7), y=round(lon * 1e7), z=alt)


def fly(points, speed=4.0, **kw):
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=305728000, y=1143546000, z=24.0)
    items = [home, item(1, Cmd.NAV_TAKEOFF, z=3.0)]
    items += [wp(k + 2, x, y) for k, (x, y) in enumerate(points)]
    items.append(item(len(items), Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION))
    fm = FlightModel(FRAME, speed, 8.0, **kw)
    fm.load(items, 1)
    fm.armed = fm.running = True
    while fm.running and fm.t < 3000:
        fm.step(0.05)
    assert not fm.running and fm.landed and not fm.armed
    assert fm.reached == list(range(1, len(items)))
    return fm, np.array([[p.x_m, p.y_m] for p in fm.track]), np.array([p.t_s for p in fm.track])


@pytest.mark.parametrize("response_s", [0.0, 0.4])
def test_a_corner_is_rounded_towards_its_inside(response_s):
    # north 30 m, then east 30 m: the corner (0, 30) is cut, never overshot
    _, xy, _ = fly([(0.0, 30.0), (30.0, 30.0)], response_s=response_s)
    corner = np.array([0.0, 30.0])
    closest = np.hypot(*(xy - corner).T).min()
    assert 0.05 < closest < 2.0  # cut inside, within WPNAV_RADIUS
    overshoot = 0.01 if response_s == 0.0 else 0.1  # a lagging vehicle swings a little wide after the cut
    assert xy[:, 0].min() > -overshoot and xy[:, 1].max() < 30.0 + overshoot


def test_the_corner_waits_for_the_next_leg_only_when_there_is_one():
    # a hold time (param1) at the corner makes the vehicle stop on it: no cut
    fm, xy, _ = fly([(0.0, 30.0), (30.0, 30.0)], response_s=0.0)
    items = list(fm.items)
    items[2] = replace(items[2], param1=2.0)
    stop = FlightModel(FRAME, 4.0, 8.0, response_s=0.0)
    stop.load(items, 1)
    stop.armed = stop.running = True
    while stop.running and stop.t < 3000:
        stop.step(0.05)
    sxy = np.array([[p.x_m, p.y_m] for p in stop.track])
    assert np.hypot(*(sxy - [0.0, 30.0]).T).min() < 0.02 < np.hypot(*(xy - [0.0, 30.0]).T).min()


def test_a_densified_circle_is_flown_close_to_the_arc_and_slowly():
    # the project's own densification of a 3 m circle: ArduCopter SITL flies it at 0.70 m/s,
    # 1 cm inside to 4 cm outside the arc (sitl_tests/corner_cut.py)
    arc = Arc((0.0, 20.0), 3.0, -math.pi / 2, 2.0 * math.pi)
    pts = [(-10.0, 17.0), (0.0, 17.0), *arc_waypoints(arc, 0.1), (10.0, 17.0)]
    fm, xy, _ = fly(pts)
    r = np.hypot(xy[:, 0], xy[:, 1] - 20.0)
    on = np.abs(r - 3.0) < 0.2
    assert -0.06 < (r[on] - 3.0).min() < 0.0
    steady = on & (xy[:, 1] > 18.0)  # away from the tangent entry and exit
    assert (r[steady] - 3.0).max() < 0.1
    v = np.array([p.speed_m_s for p in fm.track])[np.abs(r - 3.0) < 0.15]
    assert 0.6 < np.median(v) < 0.85


def test_the_paper_mission_flown_like_arducopter(paper_spec):
    """ArduCopter SITL (4.7.0-dev) flew it 3.4 cm inside D1 and 4.2 cm inside D4 (tracking margin 0),
    and 0.466 / 0.459 m outside them with the margin 0.5 m; the flight took 220 s."""
    got = {}
    for margin in (0.0, 0.5):
        spec = replace(paper_spec, vehicle=replace(paper_spec.vehicle, tracking_margin_m=margin))
        b = plan_mission(spec).bundle
        frame = LocalFrame(b.home_lat_deg, b.home_lon_deg, b.home_alt_m)
        fm = FlightModel(frame, 4.0, 8.0)
        fm.load(list(b.mission), 1)
        fm.armed = fm.running = True
        while fm.running and fm.t < 2000:
            fm.step(0.05)
        xy = spec.frame().to_local(frame.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track])))
        bare = replace(spec, vehicle=replace(spec.vehicle, tracking_margin_m=0.0))
        got[margin] = {
            c.zone: c.clearance_m for c in flown_clearance(xy, np.array([p.t_s for p in fm.track]), bare.zones())
        }
        assert 190 < fm.t < 240
    assert -0.06 < got[0.0]["D1"] < -0.01 and -0.06 < got[0.0]["D4"] < -0.01
    assert 0.44 < got[0.5]["D1"] < 0.49 and 0.44 < got[0.5]["D4"] < 0.49


def test_same_mission_same_track():
    a = fly([(0.0, 30.0), (30.0, 30.0), (30.0, 0.0)])[1]
    b = fly([(0.0, 30.0), (30.0, 30.0), (30.0, 0.0)])[1]
    assert np.array_equal(a, b)


def test_an_arc_waypoint_is_flown_on_its_circle():
    # NAV_ARC_WAYPOINT: a half circle of radius 5 m to the right (param1 = +180: clockwise)
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=305728000, y=1143546000, z=24.0)
    end = wp(3, 10.0, 0.0)
    arc = item(3, Cmd.NAV_ARC_WAYPOINT, params=(180.0, 0.0, 0.0, 0.0), x=end.x, y=end.y, z=3.0)
    items = [home, item(1, Cmd.NAV_TAKEOFF, z=3.0), wp(2, 0.0, 0.0), arc]
    fm = FlightModel(FRAME, 4.0, 8.0, response_s=0.0)
    fm.load(items, 1)
    fm.armed = fm.running = True
    while fm.running and fm.t < 300:
        fm.step(0.05)
    xy = np.array([[p.x_m, p.y_m] for p in fm.track])
    r = np.hypot(xy[:, 0] - 5.0, xy[:, 1])
    assert np.abs(r[xy[:, 1] > 0.05] - 5.0).max() < 0.02  # on the circle, over its top (clockwise from west)
    assert xy[:, 1].max() == pytest.approx(5.0, abs=0.02)
