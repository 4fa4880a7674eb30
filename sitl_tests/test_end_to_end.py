"""The CLI end to end, as separate processes: plan -> validate -> upload -> download -> fly against
`gcs-plan sim` in another process, and against ArduCopter SITL when ARDUPILOT_SITL names its binary."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.mavlink.sim.runner import free_udp_port

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(ROOT / "missions" / "paper_sec4.toml")


def gcs(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs_planner", *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )


class SimProcess:
    def __init__(self, *extra: str) -> None:
        self.port = free_udp_port()
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "gcs_planner",
                "sim",
                "--port",
                f"udpin:127.0.0.1:{self.port}",
                "--boot-delay",
                "0",
                *extra,
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        assert self.proc.stdout is not None
        self.proc.stdout.readline()  # "simulated ... copter on ..." once it listens

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def paper_home() -> str:
    """The paper mission's take-off point (its first pass's start, local (2, 0)) as LAT,LON,ALT."""
    from gcs_planner.spec import load_mission

    spec = load_mission(PAPER)
    ((lat, lon),) = spec.frame().to_geo([[2.0, 0.0]])
    return f"{lat},{lon},{spec.mission.origin[2]}"


@pytest.fixture
def sim():
    s = SimProcess("--speedup", "200", "--home", paper_home(), "--speed", "4", "--lateral-accel", "8")
    yield s
    s.close()


def test_plan_validate_upload_download_fly(sim, tmp_path):
    out = tmp_path / "out"
    assert gcs("plan", PAPER, "--out", str(out)).returncode == 0
    assert gcs("validate", str(out / "mission.plan"), "--mission", PAPER).returncode == 0
    up = gcs("upload", str(out / "mission.plan"), "--port", sim.url, "--json")
    assert up.returncode == 0, up.stderr
    result = json.loads(up.stdout)
    assert result["verified"] and [t["mission_type"] for t in result["types"]] == ["mission", "fence", "rally"]
    back = tmp_path / "back.plan"
    down = gcs("download", "--port", sim.url, "-o", str(back))
    assert down.returncode == 0, down.stderr
    plan_doc = json.loads((out / "mission.plan").read_text())
    back_doc = json.loads(back.read_text())
    assert len(back_doc["mission"]["items"]) == len(plan_doc["mission"]["items"])
    assert back_doc["geoFence"]["circles"] == plan_doc["geoFence"]["circles"]
    fly = gcs("fly", PAPER, "--port", sim.url, "--json")
    assert fly.returncode == 0, fly.stderr
    assert json.loads(fly.stdout)["verified"]


def test_fly_refuses_a_mission_planned_elsewhere():
    far = SimProcess("--home", "47.397742,8.545594,488")
    try:
        r = gcs("fly", PAPER, "--port", far.url)
        assert r.returncode == 2 and "from the mission's take-off point" in r.stderr
    finally:
        far.close()


def test_fly_with_the_built_in_simulator_reports_the_flight():
    r = gcs("fly", PAPER, "--port", "sim", "--json", "--speedup", "200")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["verified"] and 200 < s["flown_length_m"] < 240  # the route is 216.5 m
    assert 140 < s["sprayed_length_m"] < 165  # L = 152.8 m


def test_fly_flies_every_sortie_of_a_split_job_in_turn(tmp_path):
    job = tmp_path / "job.toml"
    text = (ROOT / "missions" / "paper_sec4_flight.toml").read_text()
    job.write_text(text.replace("[vehicle]\n", "[vehicle]\ntank_l = 0.3\n", 1) + "\n[spray]\nrate_l_ha = 10\n")
    r = gcs("fly", str(job), "--port", "sim", "--json", "--speedup", "200")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["verified"] and s["flown"] == ["sortie_01", "sortie_02"]
    assert s["complete"] and not s["ended_early"]  # the tank lasts each sortie (litres at the flown pace)
    # both sorties together spray the passes once: as much as the single mission (L = 154.4 m)
    assert 140 < s["sprayed_length_m"] < 170
    assert all(c["clearance_m"] >= 0.5 for c in s["zone_clearance"])


def test_invalid_mission_is_not_uploaded_without_force(sim, tmp_path):
    broken = ROOT / "tests" / "fixtures" / "plans" / "leg_through_zone.plan"
    r = gcs("upload", str(broken), "--port", sim.url)
    assert r.returncode == 1 and "does not validate" in r.stderr and "--force" in r.stderr
    forced = gcs("upload", str(broken), "--port", sim.url, "--force")
    assert forced.returncode == 0, forced.stderr


def test_exit_codes_bad_input_and_no_vehicle(tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text("{}")
    assert gcs("upload", str(bad), "--port", "udpout:127.0.0.1:9").returncode == 2
    silent = gcs("upload", PAPER, "--port", f"udpout:127.0.0.1:{free_udp_port()}", "--wait", "0.5")
    assert silent.returncode == 3 and "no autopilot heartbeat" in silent.stderr


def test_capacity_exceeded_exits_1_and_keeps_the_previous_mission(tmp_path):
    small = SimProcess("--capacity", "150", "--speedup", "200")
    try:
        assert gcs("upload", PAPER, "--port", small.url).returncode == 0
        big = gcs("upload", str(ROOT / "missions" / "l_shaped.toml"), "--port", small.url)
        assert big.returncode == 1 and "takes 150 mission items" in big.stderr
        back = tmp_path / "back.waypoints"
        assert gcs("download", "--port", small.url, "-o", str(back)).returncode == 0
        planned = json.loads(gcs("plan", PAPER, "--json").stdout)["mission_items"]
        assert len(back.read_text().splitlines()) == planned + 1  # header + the paper's items
    finally:
        small.close()


def test_clear(sim):
    assert gcs("upload", PAPER, "--port", sim.url).returncode == 0
    assert gcs("clear", "--port", sim.url).returncode == 0


@pytest.mark.skipif(
    not os.environ.get("ARDUPILOT_SITL"),
    reason="ARDUPILOT_SITL is not set (path to an ArduCopter SITL binary): skipping the real SITL run",
)
def test_against_ardupilot_sitl():
    from sitl_tests.ardupilot import run_sitl

    with run_sitl(os.environ["ARDUPILOT_SITL"], (30.5728, 114.3546, 24.0), speedup=5) as sitl:
        r = gcs("upload", PAPER, "--port", sitl.url, "--wait", "30", "--json", timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["verified"]


def test_upload_one_sortie_of_a_split_job(sim, tmp_path):
    """``upload MISSION.toml --sortie N`` puts exactly sortie N on the vehicle (as ``export --sortie N`` writes it)."""
    job = tmp_path / "job.toml"
    text = (ROOT / "missions" / "paper_sec4.toml").read_text()
    job.write_text(text.replace("[vehicle]\n", "[vehicle]\ntank_l = 0.3\n", 1) + "\n[spray]\nrate_l_ha = 10\n")
    exported = tmp_path / "s2.waypoints"
    assert gcs("export", str(job), "--sortie", "2", "--format", "waypoints", "-o", str(exported)).returncode == 0
    up = gcs("upload", str(job), "--sortie", "2", "--port", sim.url, "--json")
    assert up.returncode == 0, up.stderr
    assert json.loads(up.stdout)["verified"]
    back = tmp_path / "back.waypoints"
    assert gcs("download", "--port", sim.url, "-o", str(back)).returncode == 0
    assert len(back.read_text().splitlines()) == len(exported.read_text().splitlines())
    assert gcs("upload", str(job), "--sortie", "9", "--port", sim.url).returncode == 2
