"""Headland + swath overlap as flown by the simulated vehicle: coverage of the flown track."""

from dataclasses import replace

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

RECT = MISSIONS / "coverage" / "rect_60x40.toml"


def _flown_coverage_pct(spec) -> float:
    """Fly the planned mission in the simulator's flight model; the share of the field under the
    swath (2 r_p, square to the track) along the stretches the spray was on.

    The swath is the flown spraying runs buffered by r_p with flat ends, as ``track.track_summary``
    measures step by step (``gcs-plan fly --port sim`` prints that figure: 99.7 % for this file).
    """
    bundle = plan_mission(spec).bundle
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    limits = spec.vehicle.limits()
    fm = FlightModel(
        frame,
        limits.speed_m_s,
        limits.max_lateral_accel_m_s2,
        spray_on_pwm=spec.vehicle.spray.on_pwm,
        pump_latency_s=spec.vehicle.pump_latency_s,
    )
    fm.load(list(bundle.mission), 1)
    fm.armed = fm.running = True
    while fm.running and fm.t < 3000:
        fm.step(0.05)
    assert not fm.running
    xy = spec.frame().to_local(frame.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track])))
    on = np.array([p.spraying for p in fm.track])
    starts = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(int)))) == 1)
    ends = np.flatnonzero(np.diff(np.concatenate((on.astype(int), [0]))) == -1)
    runs = [LineString(xy[a : b + 1]) for a, b in zip(starts, ends) if b > a]
    sprayed = shapely.union_all([r.buffer(spec.vehicle.spray_radius_m, cap_style="flat") for r in runs])
    field = Polygon(spec.field.polygon)
    return 100.0 * sprayed.intersection(field).area / field.area


def test_headland_and_overlap_raise_the_flown_coverage_of_a_plain_rectangle_to_99_5_pct():
    spec = load_mission(RECT)
    assert spec.field.headland_passes == 1 and spec.vehicle.swath_overlap_pct == 10.0
    plain = replace(
        spec, field=replace(spec.field, headland_passes=0), vehicle=replace(spec.vehicle, swath_overlap_pct=0)
    )
    before, after = _flown_coverage_pct(plain), _flown_coverage_pct(spec)
    # (the plain field flew 96.7 % while each pump switch was commanded as if at cruise speed: every
    # pass end lost a metre of swath; with the switches placed at the pace flown, 99.7 %)
    assert before < after
    assert after >= 99.5, after  # 99.9 %
