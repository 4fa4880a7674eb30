"""The pace model (``core.pace``) against the simulator's flight model it stands for."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.core.pace import PaceLimits, profiles, route_pace, straight_through_next
from gcs_planner.core.route import RouteSegment
from gcs_planner.core.segments import Arc, Line
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.sim.flight import FlightModel, fly_mission, mission_pace
from gcs_planner.mavlink.sim.scurve import SCurve, jerk_ramp_s
from gcs_planner.pipeline import Stages
from gcs_planner.spec import load_mission, parse_mission

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("length_m, speed_m_s", [(0.2, 5.0), (3.0, 5.0), (40.0, 4.0), (100.0, 6.0)])
def test_the_closed_form_scurve_is_the_simulators(length_m, speed_m_s):
    ref = SCurve.plan(length_m, speed_m_s, 2.5, 1.0, jerk_ramp_s(1.0))
    p = profiles(np.array([length_m]), np.array([speed_m_s]), PaceLimits(5.0))
    assert float(p.end_s[0]) == pytest.approx(ref.end_s, rel=1e-9)
    t = np.linspace(0.0, ref.end_s, 41)
    s, v, a = (np.concatenate(x) for x in zip(*(p.state(np.array([x])) for x in t)))
    want = np.array([ref.at(x) for x in t]).T
    assert np.abs(s - want[0]).max() < 1e-4 and np.abs(v - want[1]).max() < 1e-4 and np.abs(a - want[2]).max() < 1e-3


def _model(spec, bundle) -> FlightModel:
    limits = spec.vehicle.limits()
    frame = LocalFrame(bundle.home_lat_deg, bundle.home_lon_deg, bundle.home_alt_m)
    return FlightModel(frame, limits.speed_m_s, limits.max_lateral_accel_m_s2)


def _job(name: str, **vehicle: float):
    data = tomllib.loads((ROOT / "missions" / name).read_text())
    data.get("mission", {}).pop("mission_capacity", None)
    if vehicle:
        data["vehicle"].update(vehicle)
        data["spray"] = {"rate_l_ha": 10.0}
    return parse_mission(data, name)


def _mission(name: str):
    """The paper mission flown as a whole, a 20 ha sortie, or a headland round field: its spec,
    bundle and route."""
    if name == "paper_sec4_flight":
        spec = load_mission(ROOT / "missions" / "paper_sec4_flight.toml")
        st = Stages(spec)
        return spec, st.plan().bundle, st.plan().route
    if name == "twenty_ha sortie 5":
        spec = _job("twenty_ha.toml", tank_l=20.0, flight_time_min=12.0)
        st = Stages(spec)
        m = st.sortie_missions(st.sorties(st.plan().route))[4]
        return spec, m.bundle, m.sortie.route
    spec = load_mission(ROOT / "missions" / "coverage" / "rect_60x40.toml")
    st = Stages(spec)
    return spec, st.plan().bundle, st.plan().route


# one test each, so that the workers fly them side by side
@pytest.mark.parametrize("name", ["paper_sec4_flight", "twenty_ha sortie 5", "rect_60x40 headland"])
def test_the_pace_of_a_mission_is_the_flight_models(name):
    spec, bundle, route = _mission(name)
    fm = _model(spec, bundle)
    items = list(bundle.mission)
    p = mission_pace(fm, items, 1)
    fly_mission(fm, items, 1, dt_s=0.5)
    # the whole flight, from the items (0.2 % on these) and from the route the items come from
    assert p.flight_time_s == pytest.approx(fm.t, rel=0.01), name
    planned = route_pace(list(route.segments), spec.pace_limits())[0].flight_time_s
    assert planned == pytest.approx(fm.t, rel=0.05), name
    # and when each waypoint is reached (the pump items run then)
    nav = [k for k, it in enumerate(items) if k >= 1 and it.command in (16,)]
    reached = dict(zip(fm.reached, fm.reached_s))
    sim = np.array([reached[k] for k in nav]) - reached[nav[0]]
    est = p.reached_s[: len(nav)] - p.reached_s[0]
    assert np.abs(est - sim).max() < max(2.0, 0.01 * fm.t), name


def test_straight_through_joints_need_no_waypoint():
    """A joint needs no waypoint only where the next piece goes on along the same line, the same
    way, at the same speed, with the same pump command."""

    def piece(a, b, speed=5.0, spraying=True):
        return RouteSegment(Line(a, b), speed, spraying, "pass")

    on = piece((0.0, 0.0), (10.0, 0.0))
    cases = {
        "on along the line": (piece((10.0, 0.0), (20.0, 0.0)), True),
        "another speed": (piece((10.0, 0.0), (20.0, 0.0), speed=3.0), False),
        "pump off": (piece((10.0, 0.0), (20.0, 0.0), spraying=False), False),
        "back along the line": (piece((10.0, 0.0), (5.0, 0.0)), False),
        "a corner": (piece((10.0, 0.0), (20.0, 1.0)), False),
        "an arc": (RouteSegment(Arc((10.0, 5.0), 5.0, -math.pi / 2, 1.0), 5.0, True, "pass"), False),
    }
    for name, (nxt, want) in cases.items():
        assert straight_through_next([on, nxt]).tolist() == [want, False], name


def test_legs_paced_together_are_each_paced_alone():
    """``profiles`` bisects each distinct (length, speed) once: every leg still gets its own peak
    to the bit, repeated legs (an arc's polygon) or not."""
    rng = np.random.default_rng(5)
    limits = PaceLimits(4.0)
    lengths = np.concatenate((rng.uniform(0.05, 30.0, 40), np.full(25, 0.7), np.full(10, 1.3)))
    speeds = np.concatenate((rng.uniform(0.5, 8.0, 40), np.full(25, 4.0), rng.choice([3.0, 5.0], 10)))
    order = rng.permutation(len(lengths))
    lengths, speeds = lengths[order], speeds[order]
    together = profiles(lengths, speeds, limits).phase.peak
    alone = np.array(
        [profiles(lengths[k : k + 1], speeds[k : k + 1], limits).phase.peak[0] for k in range(len(lengths))]
    )
    assert np.array_equal(together, alone)
    assert (together < speeds).sum() >= 35  # short legs, where the bisection runs


@pytest.mark.parametrize("name", ["paper_sec4", "hedgerow"])
def test_the_pace_of_pump_states_beside_the_pieces_is_the_pace_of_the_stamped_pieces(name):
    """A round of pump placement paces the cut pieces with their pump states beside them (no
    copy of each piece): the same legs and times, to the bit, as the pieces stamped with them."""
    from gcs_planner.core.spray import pump_states, stamp_pump

    stages = Stages(load_mission(ROOT / "missions" / f"{name}.toml"))
    route, _ = stages.sprayed(stages.route(), "section")
    pieces = [r.sprayed(r.spraying, None) for r in route.segments]
    starts = np.concatenate(([0.0], np.cumsum([r.segment.length_m for r in pieces])))
    commands = [(float(starts[k] + 0.4 * pieces[k].segment.length_m), k % 2 == 0) for k in range(3, len(pieces), 7)]
    stamped = stamp_pump(pieces, commands, [float(starts[5])])
    cut, states = pump_states(pieces, commands, [float(starts[5])])
    assert [r.segment for r in stamped] == [r.segment for r in cut] and [r.pump for r in stamped] == states
    limits = PaceLimits(4.0)
    a, owner_a = route_pace(stamped, limits)
    b, owner_b = route_pace(cut, limits, pump=states)
    assert np.array_equal(owner_a, owner_b) and np.array_equal(a.start_s, b.start_s)
    assert np.array_equal(a.reached_s, b.reached_s) and a.flight_time_s == b.flight_time_s
    c, _ = route_pace(cut, limits)  # the cut pieces' own (unset) states: other legs
    assert len(c.start_s) != len(a.start_s) or not np.array_equal(c.start_s, a.start_s)


def test_peaks_found_before_are_the_peaks_bisected_now(monkeypatch):
    """Short legs' peaks kept across calls (pump commands pace the route again every round) are
    the ones a bisection gives, to the bit; a call whose short legs are all known bisects none."""
    from gcs_planner.core import pace

    rng = np.random.default_rng(8)
    limits = PaceLimits(4.0)
    lengths, speeds = rng.uniform(0.05, 30.0, 60), rng.uniform(0.5, 8.0, 60)
    lengths[40:50], speeds[40:50] = lengths[:10], speeds[:10] + 0.5  # the same legs at other speeds
    known: dict[tuple[float, float], float] = {}
    first = profiles(lengths[:40], speeds[:40], limits, known=known).phase.peak
    short = int((first < speeds[:40]).sum())
    assert short >= 20 and len(known) == short
    both = profiles(lengths, speeds, limits, known=known).phase.peak
    assert np.array_equal(both, profiles(lengths, speeds, limits).phase.peak)
    calls = []
    real = pace.accel_phase
    monkeypatch.setattr(pace, "accel_phase", lambda *a: (calls.append(1), real(*a))[1])
    assert np.array_equal(profiles(lengths[::-1], speeds[::-1], limits, known=known).phase.peak, both[::-1])
    assert len(calls) == 2  # the test for short legs and the profiles: no bisection


@pytest.mark.parametrize("name", ["paper_sec4", "pond", "hedgerow", "ditch"])
def test_pump_commands_stop_at_a_placement_tried_before(name, monkeypatch):
    """The rounds that place the pump commands end when a placement comes back (the ones after
    it would repeat what it gave): the same commands as every round run, in fewer rounds."""
    from gcs_planner.core import pace, spray

    stages = Stages(load_mission(ROOT / "missions" / f"{name}.toml"))
    route, p = stages.route(), stages.problem
    control = stages.spec.spray_control()
    calls: list[int] = []
    real = pace.route_pace

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    def switched() -> tuple[tuple[float, bool, bool], ...]:
        calls.clear()
        out = spray.apply_spray_control(route, p.field, stages.target, p.spray_radius_m, control)
        return tuple((r.segment.length_m, r.spraying, r.pump_on) for r in out.segments)

    monkeypatch.setattr(pace, "route_pace", counted)
    stopped, stopped_calls = switched(), len(calls)
    monkeypatch.setattr(pace.np, "array_equal", lambda *_: False)  # no placement comes back: every round
    every, every_calls = switched(), len(calls)
    assert stopped == every
    assert every_calls == 5 and stopped_calls < every_calls
