"""Flown clearance per zone, from hand-made tracks whose distances are known exactly."""

from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.core.obstacles import Zone
from gcs_planner.track import Track, flown_clearance, zone_clearance


def test_closest_point_inside_a_long_segment_is_found_exactly():
    # two vertices 100 m apart; the closest approach (1.25 m from the circle) is mid-segment
    xy = np.array([[-50.0, 0.0], [50.0, 0.0]])
    (c,) = flown_clearance(xy, np.array([0.0, 100.0]), [Zone("tree", (10.0, 3.25), 2.0)])
    assert c.zone == "tree"
    assert c.clearance_m == pytest.approx(1.25, abs=1e-12)
    assert (c.x_m, c.y_m) == pytest.approx((10.0, 0.0))
    assert c.t_s == pytest.approx(60.0)


def test_a_track_through_a_zone_is_negative_by_its_depth():
    # an L-shaped track: the first leg passes 0.4 m from the centre of a 2 m zone, the second leg is far
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    t = np.array([0.0, 2.5, 5.0])
    zones = [Zone("inside", (5.0, 0.4), 2.0), Zone("corner", (13.0, -4.0), 1.0), Zone("far", (0.0, 10.0), 1.0)]
    inside, corner, far = flown_clearance(xy, t, zones)
    assert inside.clearance_m == pytest.approx(0.4 - 2.0)
    assert corner.clearance_m == pytest.approx(5.0 - 1.0)  # nearest at the corner vertex (10, 0)
    assert (corner.x_m, corner.y_m, corner.t_s) == pytest.approx((10.0, 0.0, 2.5))
    assert far.clearance_m == pytest.approx(10.0 - 1.0)


def test_each_zone_gets_its_own_closest_segment():
    # a square around the origin, 3 m half-side: distances from interior centres to the nearest side
    sq = np.array([[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0], [-3.0, -3.0]])
    t = np.arange(5.0)
    got = flown_clearance(sq, t, [Zone("a", (0.0, 0.0), 1.0), Zone("b", (2.0, -1.0), 0.5), Zone("c", (-2.5, 2.9), 0.1)])
    assert [round(c.clearance_m, 9) for c in got] == [2.0, 0.5, round(0.1 - 0.1, 9)]


def test_repeated_points_and_a_single_point():
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [4.0, 0.0]])
    (c,) = flown_clearance(xy, np.array([0.0, 1.0, 2.0]), [Zone("z", (2.0, 2.0), 1.0)])
    assert c.clearance_m == pytest.approx(1.0)
    (one,) = flown_clearance(np.array([[3.0, 4.0]]), np.array([7.0]), [Zone("z", (0.0, 0.0), 2.0)])
    assert (one.clearance_m, one.t_s) == pytest.approx((3.0, 7.0))
    with pytest.raises(ValueError, match="one length"):
        flown_clearance(xy, np.array([0.0]), [])


def test_zone_clearance_measures_from_the_zone_without_the_tracking_margin(paper_spec):
    spec = replace(paper_spec, vehicle=replace(paper_spec.vehicle, safety_distance_m=0.25, tracking_margin_m=0.5))
    frame = spec.frame()
    # a straight line at x = 5.5: D1 (centre (3, 10), r 2) is 2.5 m from it, D3 (14, 8), r 1 is 8.5 m
    xy = np.array([[5.5, 0.0], [5.5, 30.0]])
    track = Track(np.array([0.0, 10.0]), frame.to_geo(xy), np.full(2, 3.0), np.full(2, 3.0), np.zeros(2, bool))
    got = {c.zone: c.clearance_m for c in zone_clearance(track, spec)}
    assert set(got) == {"D1", "D2", "D3", "D4"}
    assert got["D1"] == pytest.approx(2.5 - 2.0 - 0.25, abs=1e-6)  # r + safety distance, no margin
    assert got["D3"] == pytest.approx(8.5 - 1.0 - 0.25, abs=1e-6)
