import compileall
import math
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.spec import load_mission

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"


@pytest.fixture(scope="session", autouse=True)
def _package_bytecode() -> None:
    """The package's bytecode, written once per worker where it is missing or stale: the command
    line processes the tests start then load it instead of compiling every module again, which
    they would each do with PYTHONDONTWRITEBYTECODE set (0.1-0.15 s a process, ~100 processes)."""
    compileall.compile_dir(ROOT / "gcs_planner", quiet=1)


@pytest.fixture(scope="session")
def paper_spec():
    return load_mission(MISSIONS / "paper_sec4.toml")


@pytest.fixture(scope="session")
def mission_files():
    return sorted(MISSIONS.glob("*.toml"))


def deg(a: float) -> float:
    return math.radians(a)


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """``gcs-plan ARGS`` as a separate process, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True, timeout=120, cwd=ROOT
    )


def split_pond_text() -> str:
    """pond.toml with a 1 L tank, 2 minutes per battery, 10 L/ha: a job of six sorties whose
    transits go round the pond."""
    text = (MISSIONS / "pond.toml").read_text()
    return text.replace("[vehicle]\n", "[vehicle]\ntank_l = 1\nflight_time_min = 2\n") + "\n[spray]\nrate_l_ha = 10\n"
