"""`validate`: every generated mission passes; every hand-broken plan is caught by the right check."""

from pathlib import Path

import pytest

from gcs_planner.mission.validate import validate_bundle
from gcs_planner.mission_source import load_bundle
from gcs_planner.pipeline import checks_for, plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

PLANS = Path(__file__).resolve().parents[1] / "fixtures" / "plans"
PAPER = MISSIONS / "paper_sec4.toml"


@pytest.mark.parametrize("name", sorted(p.stem for p in MISSIONS.glob("*.toml")))
def test_every_generated_mission_is_valid(name):
    spec = load_mission(MISSIONS / f"{name}.toml")
    planned = plan_mission(spec)
    assert validate_bundle(planned.bundle, checks_for(spec)) == []


@pytest.mark.parametrize(
    ("fixture", "check", "with_mission"),
    [
        ("waypoint_in_zone", "zone", False),
        ("leg_through_zone", "zone", False),
        ("waypoint_outside_fence", "fence", False),
        ("too_tight_turn", "turn", True),
        ("missing_spray_off", "spray", False),
        ("px4_unsupported_command", "unsupported-command", False),
        ("too_many_items", "capacity", False),
    ],
)
def test_each_broken_plan_is_caught(fixture, check, with_mission):
    bundle, checks, _ = load_bundle(str(PLANS / f"{fixture}.plan"))
    if with_mission:
        checks = checks_for(load_mission(PAPER))
    findings = validate_bundle(bundle, checks)
    assert check in {f.check for f in findings}, [str(f) for f in findings]
    # and the same plan without its defect is clean: the check is not firing on everything
    clean, clean_checks, _ = load_bundle(str(PAPER))
    assert validate_bundle(clean, clean_checks) == []


def test_leg_through_zone_names_the_zone_and_the_numbers():
    bundle, _, _ = load_bundle(str(PLANS / "leg_through_zone.plan"))
    findings = validate_bundle(bundle, checks_for(load_mission(PAPER)))
    (f,) = [f for f in findings if f.check == "zone"]
    assert "D1" in f.message and "radius 2.00 m" in f.message and f.seq is not None
