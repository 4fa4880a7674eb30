"""Each stage of a command runs once: the split into sorties and every route's mission bundle,
however many times a command asks for them (``pipeline.Stages``)."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import pytest

from gcs_planner import pipeline
from gcs_planner.cli import main
from gcs_planner.core import sorties
from gcs_planner.mission.items import Cmd
from gcs_planner.pipeline import Stages, _PerRoute
from gcs_planner.spec import load_mission
from tests.cli.test_resume_cli import mid_item
from tests.conftest import ROOT, split_pond_text


@pytest.fixture(scope="module")
def job(tmp_path_factory) -> Path:
    """``split_pond_text()`` as a file."""
    path = tmp_path_factory.mktemp("stages") / "job.toml"
    path.write_text(split_pond_text())
    return path


@pytest.fixture
def counted(monkeypatch):
    """How often the split ran, and how often each route (by identity) was built into a bundle."""
    splits: list[int] = []
    built: Counter[int] = Counter()
    held = []  # the routes built, kept alive so that their ids stay theirs
    split, build = sorties.plan_sorties, pipeline.build_bundle  # the split loads its module when asked for

    def plan_sorties(route, *args, **kwargs):
        splits.append(id(route))
        return split(route, *args, **kwargs)

    def build_bundle(route, *args, **kwargs):
        held.append(route)
        built[id(route)] += 1
        return build(route, *args, **kwargs)

    monkeypatch.setattr(sorties, "plan_sorties", plan_sorties)
    monkeypatch.setattr(pipeline, "build_bundle", build_bundle)
    return splits, built


def _commands(job: Path, item: int, tmp: Path) -> dict[str, list[str]]:
    return {
        "resume": ["resume", str(job), "--from-item", str(item), "--sortie", "2", "--out", str(tmp / "r")],
        "export": ["export", str(job), "--sortie", "2", "--format", "plan", "-o", str(tmp / "s2.plan")],
        "validate": ["validate", str(job)],
        "plan": ["plan", str(job), "--json"],
    }


@pytest.mark.parametrize("command", ["resume", "export", "validate", "plan"])
def test_a_command_splits_the_job_once_and_builds_each_mission_once(job, counted, tmp_path, capsys, command):
    """Each command as a user runs it (resume split the job twice and built sortie 2 twice before
    Stages kept them; the other commands hold the same promise)."""
    item = mid_item(Stages(load_mission(str(job))), 2)
    splits, built = counted
    splits.clear(), built.clear()
    assert main(_commands(job, item, tmp_path)[command]) == 0
    capsys.readouterr()
    assert len(splits) == 1, f"{command} split the job {len(splits)} times"
    assert built and max(built.values()) == 1, f"{command} built a route's bundle {max(built.values())} times"


def test_stages_ask_twice_get_the_same_answers(job, counted):
    splits, built = counted
    stages = Stages(load_mission(str(job)))
    route = stages.plan().route
    first = stages.sorties(route)
    assert first is not None and len(first.sorties) > 2
    assert stages.sorties(route) is first and stages.plan().bundle is stages.plan().bundle
    assert stages.sortie(2) is stages.sortie(2)
    assert stages.sortie(2).sortie == first.sorties[1]
    assert len(splits) == 1 and max(built.values()) == 1
    # another route, equal or not, is a stage of its own
    other = replace(route)
    assert other is not route
    stages.sorties(other)
    assert len(splits) == 2


def test_per_route_answers_belong_to_their_route():
    made: list[object] = []

    def make(route):
        made.append(route)
        return len(made)

    held: _PerRoute[int] = _PerRoute()
    a, b = object(), object()
    assert held.get(a, make) == 1 and held.get(a, make) == 1  # type: ignore[arg-type]
    assert held.get(b, make) == 2 and held.get(a, make) == 1  # type: ignore[arg-type]
    assert made == [a, b]


def test_every_sortie_shares_the_jobs_inclusion_fence(job):
    """The inclusion polygon depends on the flight area alone: found for the first mission built,
    then the same polygon for every other sortie of the job."""
    from gcs_planner.mission import fence

    stages = Stages(load_mission(str(job)))
    planned = stages.plan()
    fence._inclusion.cache_clear()
    stages.mission(stages.sorties(planned.route).sorties[0].route)
    first = fence._inclusion.cache_info().misses
    missions = stages.sortie_missions(stages.sorties(planned.route))
    assert len(missions) > 2 and first >= 1
    assert fence._inclusion.cache_info().misses == first

    def inclusion(bundle):
        return [(i.x, i.y) for i in bundle.fence if i.command == Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION]

    assert inclusion(planned.bundle)
    assert all(inclusion(m.bundle) == inclusion(planned.bundle) for m in missions)


def test_section_control_takes_its_skip_budget_from_pass_controls_coverage_when_found(monkeypatch):
    """compare sprays each route with pass control, then section control: the section budget (a share
    of pass control's skip) comes from the coverage found, not from a second skip sum."""
    from gcs_planner.core import spray

    sums: list[float] = []
    skip_and_unions = spray.skip_and_unions

    def counted(*args, **kwargs):
        out = skip_and_unions(*args, **kwargs)
        sums.append(out[0])
        return out

    monkeypatch.setattr(spray, "skip_and_unions", counted)
    spec = load_mission(ROOT / "missions" / "twenty_ha.toml")
    alone = Stages(spec)
    by_section = alone.sprayed(alone.route(), "section")
    assert len(sums) == 1  # twenty_ha's section control needs its budget
    shared = Stages(spec)
    route = shared.route()
    by_pass = shared.sprayed(route, "pass")
    assert shared.sprayed(route, "section") == by_section and len(sums) == 1
    assert by_pass[1].skip_area_m2 == pytest.approx(sums[0], rel=1e-9)
    again = shared.sprayed(route, "pass")
    assert again[0] is by_pass[0] and again[1] is by_pass[1]  # found once


def test_section_controls_freed_memory_goes_back_before_coverage_and_after_it(monkeypatch):
    """Spray control on many trees frees more than it keeps; coverage's memory would pile on it."""
    events: list[str] = []
    for name in ("apply_spray_control", "coverage_of"):
        real = getattr(pipeline, name)
        monkeypatch.setattr(
            pipeline, name, lambda *a, _real=real, _name=name, **k: (events.append(_name), _real(*a, **k))[1]
        )
    monkeypatch.setattr(pipeline, "release_freed_memory", lambda: events.append("release"))

    class Shared(pipeline.SharedFootprints):  # the arc swaths shared by spray control and coverage
        def __del__(self) -> None:
            events.append("shared freed")

    monkeypatch.setattr(pipeline, "SharedFootprints", Shared)
    stages = Stages(load_mission(ROOT / "missions" / "paper_sec4.toml"))
    stages.sprayed(stages.route(), "section")
    # the shared swaths freed before the second trim, not after it
    assert events == ["apply_spray_control", "release", "coverage_of", "shared freed", "release"]


@pytest.fixture
def measured(monkeypatch):
    """The routes whose coverage was measured, in order."""
    routes: list[object] = []
    real = pipeline.coverage_of

    def coverage_of(spec, route, *args, **kwargs):
        routes.append(route)
        return real(spec, route, *args, **kwargs)

    monkeypatch.setattr(pipeline, "coverage_of", coverage_of)
    return routes


@pytest.mark.parametrize("command", ["resume", "export", "validate", "plan"])
def test_a_command_measures_coverage_only_if_it_reports_it(job, measured, tmp_path, capsys, command):
    """Writing or checking a mission needs no coverage (on 1,000 trees it is 15 % of the plan);
    ``plan`` reports it, measured once."""
    item = mid_item(Stages(load_mission(str(job))), 2)
    measured.clear()
    assert main(_commands(job, item, tmp_path)[command]) == 0
    capsys.readouterr()
    assert len(measured) == (1 if command == "plan" else 0)


@pytest.mark.parametrize("fmt", ["plan", "waypoints", "geojson"])
def test_export_and_validate_of_a_plain_mission_measure_no_coverage(measured, tmp_path, capsys, fmt):
    mission = str(ROOT / "missions" / "paper_sec4.toml")
    assert main(["export", mission, "--format", fmt, "-o", str(tmp_path / f"m.{fmt}")]) == 0
    assert main(["validate", mission]) == 0
    capsys.readouterr()
    assert measured == []


def test_coverage_asked_later_is_the_coverage_measured_at_once(measured):
    """Measured after the mission, without spray control's arc swaths: the same figures."""
    spec = load_mission(ROOT / "missions" / "farmyard.toml")
    eager = Stages(spec).plan()
    later = Stages(spec).plan(coverage=False)
    assert len(measured) == 1
    assert later.coverage == eager.coverage and later.route == eager.route
    assert later.coverage is later.coverage and len(measured) == 2  # once per route
