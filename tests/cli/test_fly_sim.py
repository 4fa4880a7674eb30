"""``fly --port sim`` gives the simulator the mission file's own limits."""

from __future__ import annotations

from pathlib import Path

from gcs_planner.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_fly_sim_takes_the_files_mission_capacity(tmp_path, capsys):
    # the paper mission has 99 items: a vehicle taking 90 refuses it (NO_SPACE) even with --force
    text = (ROOT / "missions" / "paper_sec4.toml").read_text()
    small = tmp_path / "small.toml"
    small.write_text(text.replace("[mission]\n", "[mission]\nmission_capacity = 90\n", 1))
    assert main(["fly", str(small), "--force", "--speedup", "100"]) == 1
    assert "takes 90 mission items" in capsys.readouterr().err
