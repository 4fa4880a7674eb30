"""Pictures are written (PNG and SVG), atomically, for the paper's scenario."""

import json

from tests.conftest import MISSIONS, run_cli

PAPER = str(MISSIONS / "paper_sec4.toml")


def test_plot_png_and_svg(tmp_path):
    for name in ("plan.png", "plan.svg"):
        target = tmp_path / name
        r = run_cli("plan", PAPER, "--plot", str(target))
        assert r.returncode == 0, r.stderr
        data = target.read_bytes()
        assert data.startswith(b"\x89PNG") if name.endswith(".png") else b"<svg" in data[:500]
        assert len(data) > 20_000
    assert not list(tmp_path.glob(".*")), "no temporary files left"


def test_out_writes_the_picture_and_the_coverage_report(tmp_path):
    r = run_cli("plan", PAPER, "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "plan.png").read_bytes().startswith(b"\x89PNG")
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    for key in (
        "skip_area_m2",
        "overlap_area_m2",
        "outside_area_m2",
        "coverage_pct",
        "coverage_passes",
        "spray_switches",
        "spray_control",
    ):
        assert key in report, key
    assert 99 < report["coverage_pct"] <= 100 and len(report["coverage_passes"]) == 5


def test_bad_plot_name_is_refused(tmp_path):
    r = run_cli("plan", PAPER, "--plot", str(tmp_path / "x.jpg"))
    assert r.returncode == 2 and "--plot" in r.stderr
