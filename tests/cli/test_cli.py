"""The command line as a user runs it: outputs, files, exit codes and one-line errors."""

import json
from pathlib import Path

import pytest

from gcs_planner.cli import main
from tests.conftest import MISSIONS, run_cli

PAPER = str(MISSIONS / "paper_sec4.toml")

BASE = """
[field]
polygon = [[0, 0], [20, 0], [20, 30], [0, 30]]
[vehicle]
spray_radius = 2.0
speed = 4.0
min_turn_radius = 2.0
max_lateral_accel = 8.0
"""


run = run_cli


def test_plan_prints_a_summary_and_writes_the_report(tmp_path):
    out = tmp_path / "out"
    r = run("plan", PAPER, "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "152.79 m" in r.stdout and "17.02 m^2" in r.stdout and "D2" in r.stdout
    report = json.loads((out / "report.json").read_text())
    for key in (
        "method",
        "path_length_m",
        "baseline_length_m",
        "length_increase_pct",
        "overlap_skip_area_m2",
        "passes",
        "avoided_obstacles",
        "small_obstacles",
        "detours",
        "objective",
        "path_xy",
        "planning_time_s",
    ):
        assert key in report, key
    assert report["path_length_m"] == pytest.approx(152.79, abs=0.01)
    assert report["avoided_obstacles"] == ["D1", "D3", "D4"]
    assert report["small_obstacles"] == ["D3"]
    assert {d["name"]: d["side"] for d in report["detours"]} == {"D1": "left", "D4": "right", "D3": "left"}
    assert not list(out.glob(".*.tmp")), "no temporary files left behind"


def test_plan_json_path_follows_the_passes(capsys):
    assert main(["plan", PAPER, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    xy = report["path_xy"]
    assert xy[0] == [2.0, 0.0] and xy[-1] == pytest.approx([18.0, 30.0])
    steps = [((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5 for a, b in zip(xy, xy[1:])]
    passes = report["passes"]
    jumps = sum(
        ((b["start"][0] - a["end"][0]) ** 2 + (b["start"][1] - a["end"][1]) ** 2) ** 0.5
        for a, b in zip(passes, passes[1:])
    )  # the turns between passes come in a later stage
    sampled = sum(steps) - jumps
    # chords are a little shorter than the arcs they replace, never longer
    assert report["path_length_m"] - 0.2 < sampled <= report["path_length_m"] + 1e-9


def test_compare_prints_the_paper_table(capsys):
    assert main(["compare", PAPER]) == 0
    text = capsys.readouterr().out
    assert "improved" in text and "traditional" in text and "152.79" in text
    assert main(["compare", PAPER, "--json"]) == 0
    rows = {r["method"]: r for r in json.loads(capsys.readouterr().out)["methods"]}
    assert rows["improved"]["overlap_skip_area_m2"] == pytest.approx(17.02, abs=0.01)
    assert rows["traditional"]["path_length_m"] == pytest.approx(150.56, abs=0.1)
    assert rows["improved"]["s_reduction_pct"] > 150


BAD = {
    "missing_key": (BASE.replace("speed = 4.0\n", ""), "[vehicle] speed"),
    "wrong_type": (BASE.replace("speed = 4.0", 'speed = "fast"'), "[vehicle] speed"),
    "negative_radius": (BASE + '[[obstacles]]\nname = "pole"\ncenter = [3, 10]\nradius = -1\n', "obstacles[0].radius"),
    "self_intersecting": (
        BASE.replace("[[0, 0], [20, 0], [20, 30], [0, 30]]", "[[0, 0], [20, 30], [20, 0], [0, 30]]"),
        "[field] polygon",
    ),
    "detour_cannot_fit": (
        BASE.replace("[vehicle]", "margin = 0.5\n[vehicle]")
        + '[[obstacles]]\nname = "silo"\ncenter = [10, 15]\nradius = 11\n',
        "silo",
    ),
    "unknown_key": (BASE.replace("speed = 4.0", "sped = 4.0\nspeed = 4.0"), "[vehicle] sped"),
    "not_toml": ("[field\npolygon = 3", "file"),
    "bad_point": (BASE.replace("[0, 30]]", "[0, 30, 1]]"), "[field] polygon[3]"),
    "bad_search": (BASE + '[planner]\nsearch = "annealing"\n', "[planner] search"),
    "bad_ga_rate": (BASE + "[planner]\nga = { mutation = 1.5 }\n", "[planner] ga.mutation"),
    "bad_normalization": (BASE + '[planner]\nnormalization = "minmax"\n', "[planner] normalization"),
}


AS_A_PROCESS = {"not_toml", "detour_cannot_fit"}  # a reader's and a planner's error; the others in-process


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_naming_file_and_key_exit_2(case, tmp_path, capsys):
    text, key = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    out = tmp_path / "out"
    if case in AS_A_PROCESS:
        r = run("plan", str(path), "--out", str(out))
        code, err = r.returncode, r.stderr
    else:
        code, err = main(["plan", str(path), "--out", str(out)]), capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and key in lines[0]
    assert not out.exists(), "nothing is written for a bad mission"


def test_missing_file_is_exit_2(tmp_path):
    r = run("plan", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "nope.toml" in r.stderr and "Traceback" not in r.stderr


def test_out_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    r = run("plan", PAPER, "--out", str(f))
    assert r.returncode == 2 and "--out" in r.stderr
    assert Path(f).read_text() == "x"


def test_ga_search_with_optimality_check(capsys, monkeypatch):
    from gcs_planner import pipeline

    measured, real = [], pipeline.coverage_of  # the exact plan is compared by its objective alone
    monkeypatch.setattr(pipeline, "coverage_of", lambda *a, **k: measured.append(a) or real(*a, **k))
    assert main(["plan", PAPER, "--search", "ga", "--check-optimal", "--json"]) == 0
    assert len(measured) == 1  # the plan's own coverage, not the exact plan's
    report = json.loads(capsys.readouterr().out)
    assert report["search"] == "ga" and report["optimal"] is True
    assert report["evaluations"] == 100 + 200 * 98  # initial population, then 98 children a generation
    assert report["path_length_m"] == pytest.approx(152.79, abs=0.01)


def test_interacting_mission_reports_clusters(capsys):
    assert main(["plan", str(MISSIONS / "interacting.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    multi = [c for c in report["clusters"] if len(c["obstacles"]) > 1]
    assert {tuple(c["obstacles"]) for c in multi} >= {("tree1", "tree2", "tree3"), ("shed", "tank")}
    trees = {d["name"]: d["cluster"] for d in report["detours"] if d["name"].startswith("tree")}
    assert len(set(trees.values())) == 1, "the row of trees is one cluster"
    assert "pole" not in report["avoided_obstacles"]
    assert report["optimal"] is True and report["search"] == "exact"


def test_plan_report_has_the_whole_route(capsys):
    assert main(["plan", str(MISSIONS / "paper_rz3.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["turning_strategy"] == "paper"
    assert report["pass_order"] == [0, 2, 4, 3, 1]
    assert report["speed_changes"] == 2
    assert report["total_length_m"] > report["path_length_m"] + report["turn_length_m"] - 1e-9
    assert len(report["route_xy"]) == len(report["route_speed"])
    kinds = {s["kind"] for s in report["segments"]}
    assert {"pass", "turn"} <= kinds
    for s in report["segments"]:
        assert not s["spraying"] or s["kind"] == "pass", "spray only ever lands along passes"
        if s["type"] == "arc":
            assert s["radius_m"] > 0 and len(s["center"]) == 2
    assert report["flight_time_s"] > report["total_length_m"] / 4.0


def test_compare_prints_the_turning_table(capsys):
    assert main(["compare", str(MISSIONS / "paper_rz3.toml"), "--json"]) == 0
    turning = {r["strategy"]: r for r in json.loads(capsys.readouterr().out)["turning"]}
    assert turning["paper"]["speed_changes"] == 2 and turning["slow-down"]["speed_changes"] == 8
    # a bulb turn at r_z = 3 m bulges out of the flight area: it is routed round inside it, longer and slower
    assert turning["bulb"]["fits"] is True
    assert turning["bulb"]["flight_time_s"] > turning["slow-down"]["flight_time_s"]
    assert main(["compare", str(MISSIONS / "paper_rz3.toml")]) == 0
    text = capsys.readouterr().out
    assert "turning strategies" in text and "0 2 4 3 1" in text


def test_plan_out_writes_every_mission_file(tmp_path):
    out = tmp_path / "out"
    r = run("plan", PAPER, "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "mission.plan",
        "mission.waypoints",
        "plan.geojson",
        "plan.png",
        "report.json",
    ]
    report = json.loads((out / "report.json").read_text())
    assert report["mission_items"] > 50 and report["fence_items"] > 4 and report["rally_items"] == 1
    assert report["validation"] == [] and report["fence_left_out"] == []
    geo = json.loads((out / "plan.geojson").read_text())
    kinds = {f["properties"]["kind"] for f in geo["features"]}
    assert {"field", "flight_area", "zone", "route", "spray_on", "waypoint"} <= kinds


@pytest.mark.parametrize("fmt", ["plan", "waypoints", "geojson"])
def test_export_writes_one_file(fmt, tmp_path):
    target = tmp_path / f"m.{fmt}"
    r = run("export", PAPER, "--format", fmt, "-o", str(target))
    assert r.returncode == 0, r.stderr
    assert target.read_text().strip()


def test_validate_exit_codes(tmp_path):
    plans = Path(__file__).resolve().parents[1] / "fixtures" / "plans"
    ok = run("validate", PAPER)
    assert ok.returncode == 0 and "valid" in ok.stdout
    bad = run("validate", str(plans / "leg_through_zone.plan"), "--mission", PAPER, "--json")
    assert bad.returncode == 1
    found = json.loads(bad.stdout)
    assert found["valid"] is False and found["findings"][0]["check"] == "zone"
    for broken in ("wrong_mission_version", "not_a_plan", "short_params", "home_off_the_earth"):
        r = run("validate", str(plans / f"{broken}.plan"))
        assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


STRIP = """
[mission]
origin = { lat = 47.3977, lon = 8.5456, alt = 488.0 }
[field]
polygon = [[0, 0], [12.01, 0], [12.01, 100], [0, 100]]
[vehicle]
spray_radius = 3.0
speed = 5.0
min_turn_radius = 2.0
max_lateral_accel = 12.5
"""


def test_a_strip_a_hair_over_two_swaths_plans_two_passes_without_crawling(tmp_path, capsys):
    path = tmp_path / "strip.toml"
    path.write_text(STRIP)
    out = tmp_path / "out"
    assert main(["plan", str(path), "--out", str(out), "--json"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["pass_count"] == 2
    assert all(s["length_m"] > 1e-6 for s in report["segments"]), "no zero-length legs"
    rows = [line.split("\t") for line in (out / "mission.waypoints").read_text().splitlines()[1:]]
    speeds = [float(r[5]) for r in rows if r[3] == "178"]  # DO_CHANGE_SPEED, p2 = m/s
    assert speeds and min(speeds) >= 1.0, speeds
    spots = [(r[8], r[9]) for r in rows if r[3] == "16"]
    assert all(a != b for a, b in zip(spots, spots[1:])), "no repeated waypoints"


def test_negative_coordinates_are_option_values():
    from gcs_planner.cli import _parser

    for argv in (["sim", "--home", "-34.6,-60.5,0"], ["sim", "--home=-34.6,-60.5,0"]):
        assert _parser().parse_args(argv).home == "-34.6,-60.5,0"


def test_output_files_honour_the_umask(tmp_path):
    import os

    old = os.umask(0o022)
    try:
        out = tmp_path / "out"
        assert main(["plan", PAPER, "--out", str(out)]) == 0
        modes = {p.name: p.stat().st_mode & 0o777 for p in out.iterdir()}
        assert set(modes.values()) == {0o644}, modes
        os.umask(0o077)
        target = tmp_path / "m.plan"
        assert main(["export", PAPER, "--format", "plan", "-o", str(target)]) == 0
        assert target.stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)


def test_argparse_errors_return_2_in_process(capsys):
    assert main(["plan", PAPER, "--turning", "loop"]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert "invalid choice" in err and "loop" in err
    assert all(name in err for name in ("auto", "paper", "slow-down", "bulb")) and "Turning." not in err  # names


def test_every_help_renders(capsys):
    from gcs_planner.cli import _parser

    commands = _parser()._subparsers._group_actions[0].choices  # argparse keeps the subcommands there
    for argv in [["--help"]] + [[name, "--help"] for name in commands]:
        assert main(argv) == 0, argv
        out = capsys.readouterr().out
        assert "usage: gcs-plan" in out and "option_strings" not in out and "%(" not in out, argv


def test_a_command_parsed_alone_is_the_command_of_the_whole_parser():
    """``gcs-plan NAME ...`` builds NAME's parser alone: every command is one of the names that
    decide that, and its parser alone helps and parses as in the whole one."""
    from gcs_planner.cli import LINKED, OFFLINE, _parser

    def commands(argv):
        return _parser(argv)._subparsers._group_actions[0].choices

    whole = commands([])
    assert sorted(whole) == sorted(OFFLINE + LINKED)
    for name in whole:
        alone = commands([name])
        assert list(alone) == [name]
        assert alone[name].format_help() == whole[name].format_help(), name
    args = ["plan", PAPER, "--turning", "bulb", "--json"]
    assert vars(_parser(args).parse_args(args)) == vars(_parser([]).parse_args(args))


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", PAPER, "--bogus"],
        ["plan", PAPER, "extra"],
        ["compare", PAPER, "--x"],
        ["upload", "x.plan", "--port", "udp:1", "--bogus"],
    ],
)
def test_a_command_parsed_alone_errs_as_in_the_whole_parser(argv, capsys):
    """An unrecognised argument is the top-level parser's error: its usage line names every
    command, built alone or not."""
    from gcs_planner.cli import _parser

    errors = []
    for parser in (_parser(argv), _parser([])):
        with pytest.raises(SystemExit):
            parser.parse_args(argv)
        errors.append(capsys.readouterr().err)
    assert errors[0] == errors[1] and "{plan,compare,export,validate,upload" in errors[0]


def test_writing_onto_a_directory_names_it_and_leaves_nothing(tmp_path, capsys):
    target = tmp_path / "out.plan"
    target.mkdir()
    assert main(["export", PAPER, "--format", "plan", "-o", str(target)]) == 1
    assert f"gcs-plan: error: {target}: Is a directory" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["out.plan"] and not list(target.iterdir())


def test_a_name_ending_in_a_slash_is_a_folder_not_a_file(tmp_path, capsys):
    target = f"{tmp_path / 'out'}/"
    assert main(["export", PAPER, "--format", "plan", "-o", target]) == 1
    assert f"gcs-plan: error: {target}: Is a directory" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_writing_into_a_folder_that_is_not_there_names_the_file(tmp_path, capsys):
    target = tmp_path / "nowhere" / "out.plan"
    assert main(["export", PAPER, "--format", "plan", "-o", str(target)]) == 1
    assert f"gcs-plan: error: {target}: No such file or directory" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("command", ["sim", "download", "upload"])
def test_a_serial_port_that_is_not_there_is_a_one_line_link_error(command, tmp_path, capsys):
    port = str(tmp_path / "ttyUSB9")  # a serial device path (pyserial opens it) that nobody has
    argv = {"sim": ["sim"], "download": ["download", "-o", str(tmp_path / "b.plan")], "upload": ["upload", PAPER]}
    assert main([*argv[command], "--port", port]) == 3
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"gcs-plan: error: cannot open {port}: ") and "could not open port" in err
