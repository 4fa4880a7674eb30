import math
from pathlib import Path

import pytest

from gcs_planner.spec import load_mission

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"


@pytest.fixture(scope="session")
def paper_spec():
    return load_mission(MISSIONS / "paper_sec4.toml")


@pytest.fixture(scope="session")
def mission_files():
    return sorted(MISSIONS.glob("*.toml"))


def deg(a: float) -> float:
    return math.radians(a)
