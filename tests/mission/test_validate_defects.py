"""`validate` on seeded random defects: each defect, put at a random item of a real mission, is
reported at that item by the check that owns it (and the same mission untouched is clean)."""

from __future__ import annotations

import math
import random
from dataclasses import replace

import pytest

from gcs_planner.mission.bundle import MissionBundle
from gcs_planner.mission.items import Cmd, MissionItem
from gcs_planner.mission.validate import Checks, Finding, checks_from_fence, validate_bundle
from gcs_planner.pipeline import checks_for, plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

_EXACT = ("below home", "altitude NaN", "above the ceiling", "local frame")  # nothing else changes

# circle zones (paper), polygon zones as exclusion polygons in the fence (hedgerow), holes (pond)
_NAMES = ("paper_sec4", "hedgerow", "pond")


@pytest.fixture(scope="module", params=_NAMES)
def planned(request) -> tuple[str, MissionBundle, Checks]:
    spec = load_mission(MISSIONS / f"{request.param}.toml")
    bundle = plan_mission(spec).bundle
    assert bundle is not None
    return request.param, bundle, checks_for(spec)


def _at(bundle: MissionBundle, rng: random.Random, command: int, after: int = 2) -> int:
    """A random index of a ``command`` item past ``after`` (home, take-off)."""
    return rng.choice([k for k, it in enumerate(bundle.mission) if it.command == command and k > after])


def _with(bundle: MissionBundle, k: int, new: MissionItem) -> MissionBundle:
    items = list(bundle.mission)
    items[k] = new
    return replace(bundle, mission=tuple(items))


def _checks(findings: list[Finding], seq: int) -> set[str]:
    return {f.check for f in findings if f.seq == seq}


_DEFECTS = {  # name: (what is done to a waypoint, the check that must report it at that item)
    "below home": (lambda it: replace(it, z=-5.0), "altitude"),
    "altitude NaN": (lambda it: replace(it, z=float("nan")), "altitude"),
    "above the ceiling": (lambda it: replace(it, z=500.0), "altitude"),
    "null island": (lambda it: replace(it, x=0, y=0), "position"),
    "latitude 95": (lambda it: replace(it, x=950_000_000), "position"),
    "unknown command": (lambda it: replace(it, command=31_000), "unsupported-command"),
    "local frame": (lambda it: replace(it, frame=7), "unsupported-frame"),
    "30 m off its leg": (lambda it: replace(it, x=it.x + 2_700), "turn"),
}


@pytest.mark.parametrize("defect", sorted(_DEFECTS))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_broken_waypoint_is_reported_at_its_item(planned, defect, seed):
    name, bundle, checks = planned
    rng = random.Random(f"{name}/{defect}/{seed}")
    change, check = _DEFECTS[defect]
    k = _at(bundle, rng, Cmd.NAV_WAYPOINT)
    broken = _with(bundle, k, change(bundle.mission[k]))
    seq = bundle.mission[k].seq
    for against in (checks, checks_from_fence(bundle)):  # the mission file's checks and the fence's alone
        if check == "turn" and against.limits is None:
            continue  # turns need the vehicle's limits
        found = validate_bundle(broken, against)  # never raises: a point that is no position is a finding
        if defect in _EXACT:
            assert {(f.check, f.seq) for f in found} == {(check, seq)}, [str(f) for f in found]
        # a waypoint off its leg bends the corners before and after it too
        near = (
            set().union(*(_checks(found, s) for s in range(seq - 2, seq + 3)))
            if check == "turn"
            else _checks(found, seq)
        )
        assert check in near, (k, [str(f) for f in found])
    assert validate_bundle(bundle, checks) == []


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_bad_speed_is_reported_at_its_item(planned, seed):
    name, bundle, checks = planned
    rng = random.Random(f"{name}/speed/{seed}")
    k = _at(bundle, rng, Cmd.DO_CHANGE_SPEED, after=0)
    it = bundle.mission[k]
    for speed, why in ((0.0, "expected > 0"), (99.0, "above the vehicle's"), (0.01, "below the vehicle's minimum")):
        found = validate_bundle(_with(bundle, k, replace(it, param2=speed)), checks)
        assert [f.message for f in found if f.check == "speed" and f.seq == it.seq and why in f.message], found


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_bad_jump_and_a_lost_spray_off_are_reported(planned, seed):
    name, bundle, checks = planned
    rng = random.Random(f"{name}/jump/{seed}")
    k = _at(bundle, rng, Cmd.NAV_WAYPOINT)
    jump = replace(bundle.mission[k], command=int(Cmd.DO_JUMP), param1=len(bundle.mission) + 5, param2=-4)
    found = validate_bundle(_with(bundle, k, jump), checks)
    assert [f.message for f in found if f.check == "jump"] == [
        f"DO_JUMP to item {len(bundle.mission) + 5}, expected another item within 0..{len(bundle.mission) - 1}",
        "repeat count -4, expected >= -1",
    ]
    offs = [k for k, it in enumerate(bundle.mission) if it.command == Cmd.DO_SPRAYER and it.param1 == 0]
    k = rng.choice(offs)
    lost = replace(bundle, mission=bundle.mission[:k] + bundle.mission[k + 1 :])
    assert "spray" in {f.check for f in validate_bundle(lost, checks)}


def test_an_item_that_is_no_position_is_reported_at_every_waypoint(planned):
    """Latitude 95 at every waypoint in turn: reported there, its legs leave the fence, and they
    meet nothing (they used to crash GEOS where their box reached a polygon zone)."""
    name, bundle, checks = planned
    fence = checks_from_fence(bundle)
    for k in [k for k, it in enumerate(bundle.mission) if it.command == Cmd.NAV_WAYPOINT and k > 2][::7]:
        seq = bundle.mission[k].seq
        found = validate_bundle(_with(bundle, k, replace(bundle.mission[k], x=950_000_000)), fence)
        assert {f.check for f in found} == {"position", "fence"}, (k, [str(f) for f in found])
        assert ("position", seq) in {(f.check, f.seq) for f in found}
        assert any(f.seq == seq and "to or from an item that is no position" in f.message for f in found)


def test_a_fence_vertex_and_a_jump_at_the_boundary_are_caught(planned):
    name, bundle, checks = planned
    vertex = replace(bundle.fence[0], x=950_000_000)
    found = validate_bundle(replace(bundle, fence=(vertex, *bundle.fence[1:])), checks)
    assert ("position", "fence") in {(f.check, f.mission_type) for f in found}
    k = len(bundle.mission) - 1
    jump = replace(bundle.mission[k], command=int(Cmd.DO_JUMP), param1=len(bundle.mission), param2=0)
    assert [f.check for f in validate_bundle(_with(bundle, k, jump), checks)] == ["jump"]


def test_arc_legs_are_checked_as_arcs(tmp_path):
    """In arc mode the legs to NAV_ARC_WAYPOINT items are the arcs the autopilot flies (their
    chords cut into the zones they hug: hedgerow's fence checks flag dozens); an arc of no angle
    is a leg that cannot be drawn."""
    text = (MISSIONS / "hedgerow.toml").read_text().replace("[mission]\n", '[mission]\narc_mode = "arc"\n', 1)
    (tmp_path / "arc.toml").write_text(text)
    bundle = plan_mission(load_mission(tmp_path / "arc.toml")).bundle
    assert bundle is not None
    arcs = [k for k, it in enumerate(bundle.mission) if it.command == Cmd.NAV_ARC_WAYPOINT]
    assert len(arcs) > 10
    assert validate_bundle(bundle, checks_from_fence(bundle)) == []
    k = arcs[len(arcs) // 2]
    found = validate_bundle(
        _with(bundle, k, replace(bundle.mission[k], param1=float("nan"))), checks_from_fence(bundle)
    )
    assert [(f.check, f.seq) for f in found] == [("fence", bundle.mission[k].seq)], [str(f) for f in found]
    assert "an arc of no angle" in found[0].message


@pytest.mark.parametrize("name", ["ditch", "hedgerow", "pond"])
def test_a_mission_in_arc_mode_passes_its_own_turn_check(name, tmp_path):
    """The waypoints on either side of a NAV_ARC_WAYPOINT are no corner (the arc between them
    was: ditch failed with 118 turn findings); each arc's own radius is checked against its speed."""
    text = (MISSIONS / f"{name}.toml").read_text().replace("[mission]\n", '[mission]\narc_mode = "arc"\n', 1)
    (tmp_path / f"{name}.toml").write_text(text)
    for extra in MISSIONS.glob("*.geojson"):
        (tmp_path / extra.name).write_text(extra.read_text())
    spec = load_mission(tmp_path / f"{name}.toml")
    bundle = plan_mission(spec).bundle
    assert bundle is not None
    assert validate_bundle(bundle, checks_for(spec)) == []
    # the same chord swept over a wider angle is a tighter arc: the narrowest arc of 5 degrees or
    # more, made to sweep 179 (its radius times sin(angle / 2), a tenth of it or less)
    arcs = [k for k, it in enumerate(bundle.mission) if it.command == Cmd.NAV_ARC_WAYPOINT and abs(it.param1) >= 5.0]
    k = min(arcs, key=lambda k: abs(bundle.mission[k].param1))
    tight = replace(bundle.mission[k], param1=math.copysign(179.0, bundle.mission[k].param1))
    found = validate_bundle(_with(bundle, k, tight), checks_for(spec))
    assert [f.seq for f in found if f.check == "turn" and "the arc turns at radius" in f.message] == [tight.seq]
