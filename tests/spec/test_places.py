"""[mission] home and refill in lat/lon as well as local metres."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.geo import LocalFrame
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission

ORIGIN = (47.3977, 8.5456, 488.0)
FRAME = LocalFrame(*ORIGIN)
HOME, REFILL = (-3.0, 5.0), (60.0, -4.0)


def _latlon(xy: tuple[float, float]) -> tuple[float, float]:
    lat, lon = FRAME.to_geo(np.array([xy]))[0]
    return float(lat), float(lon)


def _write(tmp_path, home: str, refill: str = "", origin: bool = True):
    path = tmp_path / "m.toml"
    mission = "[mission]\n" + (
        f"origin = {{ lat = {ORIGIN[0]}, lon = {ORIGIN[1]}, alt = {ORIGIN[2]} }}\n" if origin else ""
    )
    path.write_text(
        f"{mission}home = {home}\n{refill}"
        "[field]\npolygon = [[0, 0], [60, 0], [60, 40], [0, 40]]\n"
        "[vehicle]\nspray_radius = 2.0\nspeed = 4.0\nmin_turn_radius = 2.0\nmax_lateral_accel = 8.0\n"
        "tank_l = 1.0\n[spray]\nrate_l_ha = 100\n"
    )
    return path


def test_home_and_refill_in_lat_lon_land_where_the_local_form_does(tmp_path):
    (hlat, hlon), (rlat, rlon) = _latlon(HOME), _latlon(REFILL)
    geo = load_mission(
        _write(tmp_path, f"{{ lat = {hlat!r}, lon = {hlon!r} }}", f"refill = {{ lat = {rlat!r}, lon = {rlon!r} }}\n")
    )
    assert geo.mission.home == pytest.approx(HOME, abs=1e-6)
    assert geo.mission.refill == pytest.approx(REFILL, abs=1e-6)
    local = load_mission(_write(tmp_path, str(list(HOME)), f"refill = {list(REFILL)}\n"))
    a, b = plan_mission(geo), plan_mission(local)
    assert a.route.home == pytest.approx(b.route.home, abs=1e-6)
    assert (a.bundle.home_lat_deg, a.bundle.home_lon_deg) == pytest.approx((hlat, hlon), abs=1e-9)


@pytest.mark.parametrize(
    ("home", "origin", "key", "words"),
    [
        ("{ lat = 47.3977, lon = 8.5456 }", False, "[mission] home", "needs [mission] origin"),
        ("{ lat = 95.0, lon = 8.5456 }", True, "[mission] home.lat", "<= 90"),
        ("{ lat = 47.3977, lng = 8.5456 }", True, "[mission] home.lng", "unknown key"),
        ("{ lat = 47.3977 }", True, "[mission] home.lon", "missing"),
        ('"here"', True, "[mission] home", "{ lat, lon } in degrees"),
    ],
)
def test_bad_lat_lon_home_is_one_line_exit_2(tmp_path, capsys, home, origin, key, words):
    path = _write(tmp_path, home, origin=origin)
    assert main(["plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: {key}: " in err[0] and words in err[0], err
    assert not (tmp_path / "out").exists()
