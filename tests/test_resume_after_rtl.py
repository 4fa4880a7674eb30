"""Resume after a failsafe RTL mid-pass: the flown track says where the spray stopped, and the
resumed mission, flown, finishes the field as the unbroken flight does (simulated time, no sockets).

Tolerances, per breakpoint, as areas of the 5 m swath:
- the track's sampling: a point every 0.1 s, 0.5 m at 5 m/s; the tank runs dry somewhere between
  the last spraying point and the next, so the stop is known to one step (2.5 m2);
- ArduCopter reaches the resumed spray's switch-on waypoint a little early or late (the S-curve
  blend): measured 0.3 m of the pass with no pump latency (1.5 m2);
- with a pump latency the switch-on leads by speed x latency (1.5 m at 0.3 s), but the vehicle
  crawls along that short lead leg (each leg is its own S-curve), so the spray starts up to the
  whole lead early: 1.3 m of the pass sprayed twice (6.4 m2) measured, bounded by speed x latency.
  The sortie seams do not show it: both sides switch at the same slow waypoint there.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import shapely

from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel, fly_mission
from gcs_planner.pipeline import Stages
from gcs_planner.spec import parse_mission
from gcs_planner.track import Track, boom_swath, spray_runs
from tests.conftest import ROOT
from tests.core.test_resume import check_joins

STEP_S = 0.1
SEAM_M2 = 1.5  # 0.3 m of the 5 m swath: the switch-on waypoint reached early or late


def pond(latency_s: float) -> Stages:
    data = tomllib.loads((ROOT / "missions" / "pond.toml").read_text())
    data["spray"] = {"rate_l_ha": 10.0}
    data["vehicle"]["pump_latency_s"] = latency_s
    return Stages(parse_mission(data, "pond.toml"))


def fly(stages: Stages, bundle, tank_l: float | None) -> tuple[FlightModel, np.ndarray, Track]:
    """``bundle`` flown by the simulator's flight model from home; the track in the file's frame."""
    spec = stages.spec
    v, limits = spec.vehicle, spec.vehicle.limits()
    home = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    fm = FlightModel(
        home,
        limits.speed_m_s,
        limits.max_lateral_accel_m_s2,
        spray_on_pwm=v.spray.on_pwm,
        pump_latency_s=v.pump_latency_s,
        litres_per_m=spec.application().litres(1.0),
        tank_l=tank_l,
    )
    fly_mission(fm, list(bundle.mission), 1 if bundle.profile.home_at_seq0 else 0, limit_s=2000.0, dt_s=STEP_S)
    latlon = home.to_geo(np.array([[p.x_m, p.y_m] for p in fm.track]))
    xy = spec.frame().to_local(latlon)
    n = len(xy)
    alt = np.array([p.alt_m for p in fm.track])
    on = np.array([p.spraying for p in fm.track])
    return fm, xy, Track(np.arange(n) * STEP_S, latlon, alt, np.zeros(n), on)


@pytest.mark.parametrize(("latency_s", "twice_m2"), [(0.0, SEAM_M2), (0.3, 5.0 * 0.3 * 5.0)])
def test_a_tank_run_dry_mid_pass_resumes_from_the_track_with_no_gap_and_no_double_dose(latency_s, twice_m2):
    stages = pond(latency_s)
    planned = stages.plan()
    r = stages.problem.spray_radius_m
    target = stages.target
    _, xu, unbroken = fly(stages, planned.bundle, None)
    fm, xa, broken = fly(stages, planned.bundle, 0.4)  # 0.4 L: dry in the second pass
    assert fm.rtl_reason == "tank empty"

    runs = spray_runs(xa, broken, slice(0, len(xa)), stages.spec.vehicle.altitude_m + 1.0)
    res = stages.resume(None, None, runs=runs)
    stop = res.stop
    assert stop is not None and not stop.snapped and stop.off_m < 0.05
    # on the second pass (x = 7.5 m), not the nearest of its neighbours 5 m either side
    assert stop.x_m == pytest.approx(7.5, abs=0.05) and 10.0 < stop.y_m < 68.0
    # the plan's own footprints: the flown part and the resumed mission spray what the plan does
    check_joins(stages, planned.route, res, stop.flown_m)
    assert res.mission.findings == ()

    _, xr, resumed = fly(stages, res.mission.bundle, None)
    # the broken flight is the unbroken one until the tank ran dry (one model, deterministic)
    k = int(np.flatnonzero(broken.spraying)[-1])
    assert np.allclose(xa[: k + 1], xu[: k + 1])
    before, after = unbroken.spraying.copy(), unbroken.spraying.copy()
    before[k + 1 :], after[:k] = False, False

    def swath(xy, on):
        return shapely.intersection(boom_swath(xy, on, r), target)

    whole = swath(xu, unbroken.spraying)
    flown, again = swath(xa, broken.spraying), swath(xr, resumed.spraying)
    gap = shapely.difference(whole, shapely.union(flown, again)).area
    # twice beyond what the unbroken flight sprays twice across the same point (detours' overlap)
    twice = shapely.intersection(flown, again).area - shapely.intersection(swath(xu, before), swath(xu, after)).area
    assert gap < SEAM_M2
    assert twice < twice_m2
