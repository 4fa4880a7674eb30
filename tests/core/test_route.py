"""The whole route: turning strategies, pass orders, speed plan, and the route contracts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from gcs_planner.core import route as route_module
from gcs_planner.core.route import plan_route
from gcs_planner.core.scenarios import random_problem
from gcs_planner.core.segments import Arc
from gcs_planner.core.turns import line_order, turn_speed_radius
from gcs_planner.core.vehicle import VehicleLimits
from gcs_planner.errors import PlanningError
from gcs_planner.spec import load_mission
from tests.checkers import assert_inside, assert_tangent_continuous
from tests.conftest import MISSIONS


def _route(name, turning):
    spec = load_mission(MISSIONS / f"{name}.toml")
    return plan_route(spec.problem(), spec.vehicle.limits(), turning=turning, home=spec.mission.home), spec


def _turns(route):
    """The turns between passes, each as its list of route segments."""
    out, current = [], []
    for r in route.segments:
        if r.kind == "turn":
            current.append(r)
        elif current:
            out.append(current)
            current = []
    return out


def test_equal_radii_fly_passes_in_order_with_four_semicircles():
    route, _ = _route("paper_sec4", "paper")
    assert route.pass_order == (0, 1, 2, 3, 4)
    turns = _turns(route)
    assert len(turns) == 4
    for t in turns:
        (arc,) = [r.segment for r in t]
        assert isinstance(arc, Arc) and arc.radius_m == pytest.approx(2.0)
        assert abs(arc.sweep_rad) == pytest.approx(math.pi)
    assert route.speed_changes == 0
    assert all(r.speed_m_s == 4.0 for r in route.segments)


@pytest.mark.parametrize(
    ("name", "order", "adjacent_turns"),
    [("paper_rz3", (0, 2, 4, 3, 1), 4), ("even_passes_rz3", (0, 2, 4, 5, 3, 1), 5)],
)
def test_skip_row_order_has_one_slow_down_resume_pair(name, order, adjacent_turns):
    route, spec = _route(name, "paper")
    v = spec.vehicle.speed_m_s
    assert route.pass_order == order
    assert route.speed_changes == 2
    slow = [r for r in route.segments if r.speed_m_s < v - 1e-9]
    assert slow and any(r.kind == "turn" for r in slow)
    assert slow[0].speed_m_s == pytest.approx(v * math.sqrt(2.0 / 3.0))  # v' = v sqrt(r / r_z), r = r_p
    # the slow turn is commanded early enough to brake to v' at max_accel before it starts
    brake = [r for r in slow if r.kind != "turn"]
    need = (v**2 - slow[0].speed_m_s ** 2) / (2 * spec.vehicle.limits().max_accel_m_s2)
    assert all(r.kind == "pass" for r in brake)
    assert sum(r.segment.length_m for r in brake) == pytest.approx(need)
    # the slow turn is the one between the two classes of lines
    assert len(_turns(route)) == len(order) - 1
    baseline, _ = _route(name, "slow-down")
    assert baseline.pass_order == tuple(range(len(order)))
    assert baseline.speed_changes == 2 * adjacent_turns


def test_skip_step_generalises_when_r_z_exceeds_twice_r_p():
    plan = line_order("paper", 8, 1.0, 2.5)  # k = 3: 0 3 6 | 7 4 1 | 2 5
    assert plan.order == (0, 3, 6, 7, 4, 1, 2, 5)
    assert sorted(plan.order) == list(range(8))
    assert len(plan.slow_turns) == 2


def test_bulb_keeps_cruise_speed_where_it_fits():
    spec = load_mission(MISSIONS / "paper_rz3.toml")
    problem = replace(spec.problem(), margin_m=12.0)
    route = plan_route(problem, spec.vehicle.limits(), turning="bulb")
    assert route.speed_changes == 0 and route.pass_order == (0, 1, 2, 3, 4)
    for t in _turns(route):
        assert sum(abs(r.segment.sweep_rad) for r in t if isinstance(r.segment, Arc)) > math.pi + 0.1  # omega


def test_auto_picks_the_fastest_strategy_that_fits():
    spec = load_mission(MISSIONS / "paper_rz3.toml")
    fits = {}
    for t in ("paper", "slow-down", "bulb"):
        try:
            fits[t] = plan_route(spec.problem(), spec.vehicle.limits(), turning=t).flight_time_s
        except PlanningError:
            pass
    auto = plan_route(spec.problem(), spec.vehicle.limits(), turning="auto")
    assert auto.flight_time_s == pytest.approx(min(fits.values()))
    assert auto.strategy == min(fits, key=fits.get)


def test_flight_time_is_distance_over_speed_plus_acceleration():
    route, spec = _route("paper_sec4", "paper")
    v, a = spec.vehicle.speed_m_s, spec.vehicle.limits().max_accel_m_s2
    assert route.flight_time_s == pytest.approx(route.total_length_m / v + v / a)
    slow, _ = _route("paper_rz3", "paper")
    vs = 4.0 * math.sqrt(2.0 / 3.0)
    pure = sum(r.segment.length_m / r.speed_m_s for r in slow.segments)
    assert slow.flight_time_s == pytest.approx(pure + 4.0 / 2.0 + 2 * (4.0 - vs) ** 2 / (2 * 2.0 * 4.0))


def test_spraying_only_on_passes_and_route_starts_and_ends_at_home():
    route, _ = _route("paper_sec4", "auto")
    assert all(r.spraying == (r.kind == "pass") for r in route.segments)
    assert math.dist(route.segments[0].segment.start, route.home) < 1e-9
    assert math.dist(route.segments[-1].segment.end, route.home) < 1e-9


def _check_route_contracts(route, problem):
    segs = [r.segment for r in route.segments]
    assert_tangent_continuous(segs)
    for r in route.segments:
        if isinstance(r.segment, Arc):
            assert r.segment.radius_m >= route.limits.radius_at(r.speed_m_s) - 1e-9
    xy, speed = route.sampled(0.05)
    assert len(xy) == len(speed)
    assert_inside(xy, problem.flight_area)


@pytest.mark.parametrize("name", sorted(p.stem for p in MISSIONS.glob("*.toml")))
def test_every_bundled_mission_route_is_tangent_continuous_and_inside(name):
    route, spec = _route(name, "auto")
    _check_route_contracts(route, spec.problem())


@pytest.mark.parametrize("seed", range(12))
def test_random_scenarios_route_contracts(seed):
    rng = np.random.default_rng(100 + seed)
    rp, rz = float(rng.uniform(1.5, 4.0)), float(rng.uniform(1.0, 5.0))
    problem = random_problem(
        rng,
        width_m=60,
        length_m=80,
        obstacles=int(rng.integers(0, 6)),
        radius_m=(0.5, 3.0),
        spray_radius_m=rp,
        turn_radius_m=rz,
        clustered=0.3,
    )
    limits = VehicleLimits.from_cruise(float(rng.uniform(3, 7)), rz)
    try:
        route = plan_route(problem, limits, turning="auto")
    except PlanningError as exc:
        pytest.skip(f"seeded scenario has no safe plan: {exc}")
    _check_route_contracts(route, problem)
    assert sorted(route.pass_order) == list(range(len(route.pass_order)))


def test_home_outside_the_flight_area_is_refused():
    spec = load_mission(MISSIONS / "paper_sec4.toml")
    with pytest.raises(PlanningError, match="home") as info:
        plan_route(spec.problem(), spec.vehicle.limits(), home=(100.0, 100.0))
    assert info.value.key == "[mission] home"


def test_a_turn_that_would_need_less_than_the_minimum_speed_is_flown_at_cruise():
    limits = VehicleLimits.from_cruise(4.0, 2.0, min_speed_m_s=1.5)
    # gap 0.2 m: a slowed semicircle of 0.1 m would need sqrt(8 * 0.1) = 0.89 m/s < 1.5 m/s
    assert turn_speed_radius(limits, 0.2, may_slow=True) == (4.0, 2.0)
    speed, radius = turn_speed_radius(limits, 2.0, may_slow=True)  # 1 m at 2.83 m/s is fine
    assert radius == 1.0 and speed == pytest.approx(math.sqrt(8.0))


@pytest.mark.parametrize("name", ["ditch", "pond"])  # polygon zones (legs that must turn away first), circles
def test_the_routers_remembered_legs_are_the_legs_a_fresh_router_finds(name):
    """``_Router._leg`` keeps each leg it found: asked again, or asked after other legs, it gives
    what a router that never saw them gives, to the bit and to the sign of zero."""
    import warnings

    from gcs_planner.core.route import _Router

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = load_mission(MISSIONS / f"{name}.toml").problem()
    rz = 2.5
    x0, y0, x1, y1 = problem.field.bounds
    rng = np.random.default_rng(8)
    ends = [
        (
            (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(-4, 4))),
            (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))),
        )
        for _ in range(16)
    ]
    asks = [(a, b, clear) for a, b in ends for clear in (False, True)]  # the same ends, clear or not
    asks += [((0.0, y0 + 5.0, 0.0), (0.0, y0 - 20.0), False), ((-0.0, y0 + 5.0, 0.0), (0.0, y0 - 20.0), False)]
    remembering = _Router(problem, rz)
    for a, b, clear in asks + asks[::-1]:  # each asked twice, among others
        got = remembering._leg(a, b, clear=clear)
        assert repr(got) == repr(_Router(problem, rz)._leg(a, b, clear=clear)), (a, b, clear)
        got.clear()  # a caller's copy: the remembered leg stays whole
    assert len(remembering._legs) == len(asks)


def test_the_last_check_finds_a_turn_that_enters_a_zone():
    """The route's last zone check looks at every piece a zone is near (``may_meet_zones``):
    a zone put on a turn is found, and one beside no piece leaves the route as it is."""
    from gcs_planner.core.obstacles import Zone
    from gcs_planner.core.route import _check_fits, _DoesNotFit
    from gcs_planner.core.segments import points_along

    route, spec = _route("paper_sec4", "paper")
    problem = spec.problem()
    turn = next(r.segment for r in route.segments if r.kind == "turn")
    middle = points_along([turn], np.array([turn.length_m / 2]))[0]
    on_turn = Zone("on the turn", (float(middle[0]), float(middle[1])), 0.3)
    far = Zone("far", (-500.0, -500.0), 0.3)
    _check_fits(route, replace(problem, zones=problem.zones + (far,)))
    with pytest.raises(_DoesNotFit, match="a turn enters zone 'on the turn'"):
        _check_fits(route, replace(problem, zones=problem.zones + (on_turn,)))


def test_a_route_is_sampled_once_per_tolerance_and_its_samples_are_read_only(monkeypatch):
    """The fence, the report and the GeoJSON export ask for the same samples: found once, the
    same points as a fresh sampling, and not writable (every caller shares them); a route made
    from it by ``replace`` samples its own."""
    route, _ = _route("twenty_ha", "auto")
    fresh = type(route)(
        **{f: getattr(route, f) for f in ("strategy", "plan", "segments", "pass_order", "home", "limits")}
    )
    calls = []
    sample = route_module.samples_of
    monkeypatch.setattr(route_module, "samples_of", lambda segs, tol: calls.append(tol) or sample(segs, tol))
    xy, speed = route.sampled(0.05)
    n = len(calls)
    again = route.sampled(0.05)
    assert n > 0 and len(calls) == n and again[0] is xy and again[1] is speed
    assert route.sampled(0.02)[0] is not xy and len(calls) > n  # another tolerance: sampled anew
    want_xy, want_speed = fresh.sampled(0.05)
    assert np.array_equal(xy, want_xy) and np.array_equal(speed, want_speed)
    # the points each piece's own ``sample`` gives, each at its piece's speed, the route's end last
    one_by_one = [r.segment.sample(0.05) for r in route.segments]
    assert np.array_equal(xy, np.vstack([*one_by_one, [route.segments[-1].segment.end]]))
    each = [r.speed_m_s for r, pts in zip(route.segments, one_by_one) for _ in pts]
    assert np.array_equal(speed, [*each, route.segments[-1].speed_m_s])
    assert not xy.flags.writeable and not speed.flags.writeable
    # the route's end at its last piece's speed (not the first's: a route that lands slower)
    last = route.segments[-1]
    slower = replace(route, segments=(*route.segments[:-1], replace(last, speed_m_s=last.speed_m_s / 2)))
    assert slower.sampled(0.05)[1][-1] == last.speed_m_s / 2 != speed[0]
    with pytest.raises(ValueError):
        xy[0, 0] = 0.0
    assert replace(route, notes=("x",))._samples == {}


def test_a_copied_or_pickled_route_carries_no_samples_and_samples_the_same_points():
    import copy
    import pickle

    route, _ = _route("paper_sec4", "auto")
    xy, _ = route.sampled(0.05)
    for other in (pickle.loads(pickle.dumps(route)), copy.deepcopy(route), copy.copy(route)):
        assert other == route and other._samples == {}
        again, _ = other.sampled(0.05)
        assert np.array_equal(again, xy) and not again.flags.writeable
    assert len(pickle.dumps(route)) == len(pickle.dumps(pickle.loads(pickle.dumps(route))))
