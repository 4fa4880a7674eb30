"""Route -> mission items: densification, speed and spray commands, profiles."""

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.core.segments import Arc, Line
from gcs_planner.mission import densify
from gcs_planner.mission.convert import MissionSettings, SprayOutput, route_to_mission, waypoint_xy
from gcs_planner.mission.densify import arc_waypoints, polyline_deviation, touch_angles
from gcs_planner.mission.items import Cmd, Frame
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS


def _planned(name="paper_sec4", **mission):
    spec = load_mission(MISSIONS / f"{name}.toml")
    if mission:
        spec = replace(spec, mission=replace(spec.mission, **mission))
    return spec, plan_mission(spec)


@pytest.mark.parametrize("tol", [0.02, 0.05, 0.1, 0.2])
def test_densified_legs_stay_within_the_chord_tolerance_of_the_arcs(tol):
    spec, planned = _planned(chord_tolerance_m=tol, min_waypoint_spacing_m=0.0)
    route = planned.route
    segs = [r.segment for r in route.segments]
    # the polyline the autopilot flies, in local metres, before degE7 rounding
    pts = [segs[0].start]
    for s in segs:
        pts += arc_waypoints(s, tol) if isinstance(s, Arc) else [s.end]
    assert polyline_deviation(segs, np.array(pts)) <= tol + 1e-9
    # and after rounding to degE7, within a centimetre more
    xy = waypoint_xy(list(planned.bundle.mission), spec.frame())
    assert polyline_deviation(segs, xy) <= tol + 0.01


def test_polyline_deviation_is_the_segments_own_distance_at_every_sample(monkeypatch):
    # the array form against Line/Arc.distance_to, on seeded lines and arcs of either turn
    rng = np.random.default_rng(11)
    for _ in range(20):
        segs = [
            Line(tuple(rng.uniform(-10, 10, 2)), tuple(rng.uniform(-10, 10, 2)))
            if rng.random() < 0.5
            else Arc(tuple(rng.uniform(-5, 5, 2)), float(rng.uniform(0.5, 5)), *map(float, rng.uniform(-6, 6, 2)))
            for _ in range(5)
        ]
        pts = rng.uniform(-8, 8, 2) + rng.uniform(-2, 2, (3, 2))
        samples = [
            a + t * (b - a)
            for a, b in zip(pts[:-1], pts[1:])
            for t in np.linspace(0.0, 1.0, max(2, int(np.hypot(*(b - a)) / 0.01) + 1))
        ]
        expected = max(min(s.distance_to((float(p[0]), float(p[1]))) for s in segs) for p in samples)
        whole = polyline_deviation(segs, pts)
        assert whole == pytest.approx(expected, abs=1e-12)
        with monkeypatch.context() as m:  # in blocks of a sample or two: the same
            m.setattr(densify, "_CELLS", 7)
            assert polyline_deviation(segs, pts) == whole
    assert polyline_deviation(segs, pts[:1]) == polyline_deviation(segs, pts[:0]) == 0.0  # no leg


def test_circumscribed_legs_never_come_closer_to_an_arc_centre_than_the_arc():
    rng = np.random.default_rng(5)
    for _ in range(200):
        arc = Arc((0.0, 0.0), float(rng.uniform(0.5, 10)), float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
        pts = np.array([arc.start, *arc_waypoints(arc, float(rng.uniform(0.01, 0.3)))])
        for a, b in zip(pts[:-1], pts[1:]):
            # distance from the centre to the segment a-b
            d = b - a
            t = np.clip(-(a @ d) / (d @ d), 0, 1) if d @ d > 0 else 0.0
            assert np.hypot(*(a + t * d)) >= arc.radius_m - 1e-9


def test_paper_mission_legs_keep_the_zone_clearance():
    spec, planned = _planned(chord_tolerance_m=0.1)
    xy = waypoint_xy(list(planned.bundle.mission), spec.frame())
    for z in spec.problem().zones:
        for a, b in zip(xy[:-1], xy[1:]):
            d = b - a
            c = np.asarray(z.center)
            t = np.clip(((c - a) @ d) / (d @ d), 0, 1) if d @ d > 0 else 0.0
            assert np.hypot(*(a + t * d - c)) >= z.radius_m - 0.01  # degE7 rounding


def test_items_follow_the_route():
    spec = load_mission(MISSIONS / "paper_rz3.toml")
    planned = plan_mission(spec, spray_control="pass")
    items = planned.bundle.mission
    assert items[0].command == Cmd.NAV_WAYPOINT and items[0].frame == Frame.GLOBAL  # ArduPilot home
    assert items[1].command == Cmd.NAV_TAKEOFF and items[1].z == spec.vehicle.altitude_m and items[1].current == 1
    assert items[-1].command == Cmd.NAV_RETURN_TO_LAUNCH
    speeds = [i.param2 for i in items if i.command == Cmd.DO_CHANGE_SPEED]
    v = spec.vehicle.speed_m_s
    assert speeds[0] == v and speeds[1:] == [pytest.approx(v * math.sqrt(2 / 3)), v]  # one slow-down pair
    for i in items:
        if i.command == Cmd.DO_CHANGE_SPEED:
            assert (i.param1, i.param3) == (1.0, -1.0)  # ground speed, throttle unchanged
    spray = [i.param1 for i in items if i.command == Cmd.DO_SPRAYER]
    assert spray == [1.0, 0.0] * len(planned.route.pass_order), "on and off once per pass"
    section = [
        i.param1 for i in plan_mission(spec, spray_control="section").bundle.mission if i.command == Cmd.DO_SPRAYER
    ]
    assert len(section) > len(spray) and section == [1.0, 0.0] * (len(section) // 2), "more switching, balanced"
    nav = [i for i in items[1:] if i.has_position]
    assert all(i.frame == Frame.GLOBAL_RELATIVE_ALT for i in nav)


def test_px4_profile_has_no_home_item_and_switches_the_pump_with_do_set_actuator():
    spec, planned = _planned()
    route = planned.route
    items = route_to_mission(
        route, spec.frame(), PROFILES["px4"], MissionSettings(3.0, spray=SprayOutput("actuator", 2))
    )
    assert items[0].command == Cmd.NAV_TAKEOFF and math.isnan(items[0].param4)
    pump = [i for i in items if i.command == Cmd.DO_SET_ACTUATOR]
    assert [i.param2 for i in pump[:2]] == [1.0, -1.0]  # actuator 2: on, then off
    assert all(math.isnan(p) for i in pump for p in (i.param1, i.param3, i.param4))  # the others left alone
    assert all(i.frame == Frame.MISSION for i in pump)  # PX4 parses DO_SET_ACTUATOR only in MAV_FRAME_MISSION
    assert all(i.command in PROFILES["px4"].commands for i in items)
    assert Cmd.DO_SET_SERVO not in PROFILES["px4"].commands and Cmd.DO_SET_RELAY not in PROFILES["px4"].commands


def test_arc_mode_emits_one_arc_waypoint_per_arc():
    spec, planned = _planned(arc_mode="arc")
    arcs = [r for r in planned.route.segments if isinstance(r.segment, Arc) and r.segment.length_m > 1e-9]
    items = [i for i in planned.bundle.mission if i.command == Cmd.NAV_ARC_WAYPOINT]
    assert len(items) == len(arcs)
    for it, r in zip(items, arcs):
        assert it.param1 == pytest.approx(-math.degrees(r.segment.sweep_rad))  # positive clockwise


def test_touch_angles_are_where_each_zone_outside_an_arc_and_near_it_comes_closest():
    """The bulk touch angles against each arc and zone taken one by one: a zone within the reach
    of the arc (exact distance) with some of it outside the arc's circle touches it at its
    direction from the centre; the tree's pairs lose none of them."""
    from gcs_planner.mission.convert import _zones_near

    rng = np.random.default_rng(21)
    arcs = [
        Arc((rng.uniform(0, 40), rng.uniform(0, 40)), rng.uniform(2, 8), rng.uniform(-3, 3), rng.uniform(-4, 4))
        for _ in range(60)
    ]
    centers = rng.uniform(-5, 45, (60, 2))
    radii = rng.uniform(0.3, 2.0, 60)
    reach = 0.5
    want = [
        [
            math.atan2(c[1] - arc.center[1], c[0] - arc.center[0])
            for c, r in zip(centers.tolist(), radii.tolist())
            if arc.distance_to(tuple(c)) - r <= reach and math.dist(c, arc.center) + r > arc.radius_m + 1e-9
        ]
        for arc in arcs
    ]
    assert sum(map(len, want)) > 20 and sum(not w for w in want) > 5  # arcs with touches and without
    every = np.divmod(np.arange(len(arcs) * len(radii)), len(radii))
    assert touch_angles(arcs, centers, radii, every, reach) == want
    assert touch_angles(arcs, centers, radii, _zones_near(arcs, (centers, radii), reach), reach) == want
    assert touch_angles(arcs, centers[:0], radii[:0], _zones_near(arcs, (centers[:0], radii[:0]), reach), reach) == [
        [] for _ in arcs
    ]


def test_pieces_of_no_length_change_no_item():
    """A route with a piece of no length before every arc (an arc of no sweep, a line from a point
    to itself) flies the same items: the arcs' waypoints, touch points included, stay each with
    its own arc."""
    spec, planned = _planned("farmyard")
    route = planned.route
    padded = []
    for k, r in enumerate(route.segments):
        if isinstance(r.segment, Arc):
            p = r.segment.start
            none = Arc(r.segment.center, r.segment.radius_m, r.segment.start_angle_rad, 0.0) if k % 2 else Line(p, p)
            padded.append(replace(r, segment=none))
        padded.append(r)
    assert len(padded) > len(route.segments) + 10
    ap, settings = PROFILES["ardupilot"], MissionSettings(3.0)
    want = route_to_mission(route, spec.frame(), ap, settings)
    assert route_to_mission(replace(route, segments=tuple(padded)), spec.frame(), ap, settings) == want
