"""What `plan` leaves unloaded, and the shortcuts that let it: each checked against what it replaces."""

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.cli import _one_blas_thread
from gcs_planner.geo import LocalFrame
from gcs_planner.mission.items import Cmd, _location_commands, has_location
from tests.conftest import MISSIONS, ROOT, split_pond_text


def test_own_commands_located_exactly_as_the_dialect_says():
    dialect = _location_commands()
    for cmd in Cmd:
        assert has_location(cmd) == (int(cmd) in dialect), cmd.name
    # a command that is not ours is read from the dialect
    assert has_location(17) and 17 in dialect  # NAV_LOITER_UNLIM
    assert not has_location(176) and 176 not in dialect  # DO_SET_MODE


def _modules_after(code: str) -> set[str]:
    """The modules loaded once ``code`` has run in a fresh interpreter, on this tree's gcs_planner
    whatever is installed."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    code = "import sys\n" + code + "print(' '.join(sys.modules))\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def test_plan_loads_neither_pymavlink_nor_matplotlib():
    code = (
        "import sys, io, contextlib\n"
        "from gcs_planner.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        f"    assert main(['plan', {str(MISSIONS / 'paper_sec4.toml')!r}]) == 0\n"
    )
    loaded = _modules_after(code)
    assert "gcs_planner" in loaded and "pyproj" in loaded  # it did plan, with lat/lon
    assert "pymavlink" not in loaded and "matplotlib" not in loaded and "mavsdk" not in loaded


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads in /proc (Linux)")
def test_the_console_entry_runs_one_blas_thread_and_exits_frozen(tmp_path):
    # numpy's OpenBLAS starts a thread per core less one on import: the command line asks for
    # none; the script's entry freezes the objects out of the last collections, exit handlers
    # still run and the files written are whole
    code = (
        "import atexit, gc, os, sys\n"
        "atexit.register(lambda: print(len(os.listdir('/proc/self/task')), os.environ.get('OPENBLAS_NUM_THREADS'),"
        " gc.get_freeze_count() > 0))\n"
        "from gcs_planner.cli import console_main\n"
        f"sys.argv = ['gcs-plan', 'plan', {str(MISSIONS / 'paper_sec4.toml')!r}, '--out', {str(tmp_path)!r}]\n"
        "sys.exit(console_main())\n"
    )
    # (OMP_NUM_THREADS too: OpenBLAS reads it when its own variable is unset)
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1] == "1 1 True"  # one thread (on one core too: the variable)
    assert json.loads((tmp_path / "report.json").read_text())["passes"]


def test_the_users_own_blas_thread_count_stands(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    _one_blas_thread()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2"
    monkeypatch.delenv("OPENBLAS_NUM_THREADS")
    _one_blas_thread()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"


# what a plain field's plan never calls: a job in sorties, a resumed one, clusters of zones, a
# field read from GeoJSON or KML, the sprayer's parameters
_NOT_FOR_A_PLAIN_FIELD = {
    "gcs_planner.core.sorties",
    "gcs_planner.core.work",
    "gcs_planner.core.resume",
    "gcs_planner.core.chain",
    "gcs_planner.mission.sorties",
    "gcs_planner.mission.sprayer",
    "gcs_planner.formats.field_files",
    # nor the link commands' parsers (a command line builds its own command's alone)
    "gcs_planner.cli.link_cmds",
    "gcs_planner.cli.resume_cmd",
    "gcs_planner.cli.monitor",
}


def _plan_modules(path: Path) -> set[str]:
    code = (
        "import sys, io, contextlib\n"
        "from gcs_planner.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        f"    assert main(['plan', {str(path)!r}]) == 0\n"
    )
    loaded = _modules_after(code)
    assert "gcs_planner.core.route" in loaded  # it did plan
    return loaded


def test_plan_of_a_plain_field_loads_none_of_the_rest():
    loaded = _plan_modules(MISSIONS / "paper_sec4.toml")
    assert not loaded & _NOT_FOR_A_PLAIN_FIELD
    assert "numpy.ma" not in loaded  # np.unique, np.isin, np.setdiff1d load it: none of them is used


def test_plan_of_a_job_in_sorties_loads_the_splitter(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text(split_pond_text())
    loaded = _plan_modules(job)
    assert {"gcs_planner.core.sorties", "gcs_planner.mission.sorties"} <= loaded


_PLANNING = {"gcs_planner.pipeline", "gcs_planner.core.route", "shapely", "pyproj", "matplotlib"}


def test_a_command_loads_outside_the_warnings_block():
    """numpy's warning filters, set when the command first imports it, outlive the command's
    own (``main`` shows InputWarnings in a block that restores the filters on the way out)."""
    code = (
        "import io, contextlib, warnings\n"
        "from gcs_planner.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        f"    assert main(['plan', {str(MISSIONS / 'paper_sec4.toml')!r}]) == 0\n"
        "kept = [f for f in warnings.filters if f[1] is not None and 'numpy' in f[1].pattern]\n"
        "assert kept, warnings.filters\n"
    )
    assert "numpy" in _modules_after(code)


def test_the_parser_and_help_load_no_command():
    code = (
        "import sys, io, contextlib\n"
        "from gcs_planner.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['--help']) == 0 and main(['plan', '--help']) == 0\n"
    )
    loaded = _modules_after(code)
    assert "gcs_planner.cli" in loaded
    assert not loaded & (_PLANNING | {"numpy", "pymavlink", "gcs_planner.cli.plan_cmds"})


@pytest.fixture(scope="module")
def paper_plan(tmp_path_factory) -> Path:
    """The paper mission as a QGroundControl .plan file."""
    from gcs_planner.cli import main

    out = tmp_path_factory.mktemp("paper")
    assert main(["plan", str(MISSIONS / "paper_sec4.toml"), "--out", str(out)]) == 0
    return out / "mission.plan"


@pytest.mark.parametrize("command", ["download", "clear", "upload"])
def test_link_commands_on_no_mission_file_load_no_planning_core(command, tmp_path, paper_plan):
    back = str(tmp_path / "back.plan")
    what = {"download": ["download", "-o", back], "clear": ["clear"], "upload": ["upload", str(paper_plan)]}
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as quiet:  # held: no other test's vehicle takes the port
        quiet.bind(("127.0.0.1", 0))
        args = [*what[command], "--port", f"udpout:127.0.0.1:{quiet.getsockname()[1]}", "--wait", "0.2"]
        code = (
            "import io, contextlib\n"
            "from gcs_planner.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
            f"    assert main({args!r}) == 3  # (validated, for upload, then) nobody answers: a link error\n"
        )
        loaded = _modules_after(code)
    assert "pymavlink" in loaded and "gcs_planner.mavlink.link" in loaded  # it did open the link
    assert not loaded & (_PLANNING - {"shapely", "pyproj"} if command == "upload" else _PLANNING)


def test_validating_a_plan_file_loads_no_planning_core(paper_plan):
    code = (
        "import sys, io, contextlib\n"
        "from gcs_planner.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main(['validate', {str(paper_plan)!r}]) == 0\n"
    )
    loaded = _modules_after(code)
    assert "gcs_planner.mission.validate" in loaded and "shapely" in loaded and "pyproj" in loaded  # it checked
    assert not loaded & (_PLANNING - {"shapely", "pyproj"})


def test_the_simulator_loads_no_planning_core():
    """``gcs-plan sim`` (and ``fly --port sim``'s vehicle) runs on the items alone."""
    loaded = _modules_after("import gcs_planner.mavlink.sim.runner, gcs_planner.mavlink.link\n")
    assert "pymavlink" in loaded and "gcs_planner.core.pace" in loaded  # it flies at the planner's pace
    assert not loaded & _PLANNING


def test_reading_a_mission_file_loads_no_pyproj():
    code = (
        f"import sys\nfrom gcs_planner.spec import load_mission\nload_mission({str(MISSIONS / 'paper_sec4.toml')!r})\n"
    )
    loaded = _modules_after(code)
    assert "gcs_planner" in loaded and "pyproj" not in loaded


@pytest.mark.parametrize("origin", [(30.5728, 114.3546), (52.2, 0.12), (-33.9, -70.6)])
def test_frame_pipelines_are_the_ones_pyproj_derives(origin):
    from pyproj import CRS, Transformer

    lat, lon = origin
    local = CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +ellps=WGS84 +units=m")
    to_geo = Transformer.from_crs(local, CRS.from_epsg(4326), always_xy=True)
    xy = np.random.default_rng(3).uniform(-5000.0, 5000.0, (500, 2))
    frame = LocalFrame(lat, lon)
    lon_deg, lat_deg = to_geo.transform(xy[:, 0], xy[:, 1])
    assert np.array_equal(frame.to_geo(xy), np.column_stack((lat_deg, lon_deg)))
    x, y = Transformer.from_crs(CRS.from_epsg(4326), local, always_xy=True).transform(lon_deg, lat_deg)
    assert np.array_equal(frame.to_local(np.column_stack((lat_deg, lon_deg))), np.column_stack((x, y)))
