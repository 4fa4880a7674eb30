"""Live progress: the per-item plan, the tracker on a fake telemetry stream, the three outputs, and
``monitor`` / ``fly`` against the built-in simulator over real UDP sockets."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as apm

from gcs_planner.cli import main
from gcs_planner.cli.progress import (
    Current,
    JobPlan,
    MissionPlan,
    Tracker,
    clock_text,
    from_mavlink,
    is_rtl,
)
from gcs_planner.cli.progress_output import ProgressOutput
from gcs_planner.geo import LocalFrame
from gcs_planner.mavlink.messages import Heartbeat, ItemReached, Position, StatusText
from gcs_planner.mission.items import Cmd, Frame, item

ROOT = Path(__file__).resolve().parents[2]
FRAME = LocalFrame(30.5728, 114.3546, 24.0)
KEYS = {
    "type",
    "t_s",
    "item",
    "items",
    "sortie",
    "sorties",
    "sprayed_pct",
    "litres_left",
    "eta_s",
    "job_eta_s",
    "lat_deg",
    "lon_deg",
    "armed",
    "rtl",
    "done",
}


def wp(seq: int, x: float, y: float):
    ((lat, lon),) = FRAME.to_geo(np.array([[x, y]]))
    return item(seq, Cmd.NAV_WAYPOINT, x=round(lat * 1e7), y=round(lon * 1e7), z=3.0)


def mission(pass_m: float = 100.0):
    """Home, take-off, 4 m/s, pump on, a pass north of ``pass_m``, pump off, 20 m east, RTL."""
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=305728000, y=1143546000, z=24.0)
    return [
        home,
        item(1, Cmd.NAV_TAKEOFF, z=3.0),
        item(2, Cmd.DO_CHANGE_SPEED, params=(1.0, 4.0, -1.0, 0.0)),
        item(3, Cmd.DO_SPRAYER, params=(1.0, 0.0, 0.0, 0.0)),
        wp(4, 0.0, pass_m),
        item(5, Cmd.DO_SPRAYER, params=(0.0, 0.0, 0.0, 0.0)),
        wp(6, 20.0, pass_m),
        item(7, Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION),
    ]


def test_the_plan_per_item_from_the_mission_items():
    p = MissionPlan.from_items(mission(), FRAME, 5.0, first=1)
    assert p.last == 7 and p.first == 1
    assert p.sprayed_m[4] == pytest.approx(100.0, abs=0.05) and p.sprayed_m[7] == p.sprayed_m[4]
    assert p.dist_m[6] == pytest.approx(120.0, abs=0.05)
    assert p.dist_m[7] == pytest.approx(120.0 + np.hypot(20.0, 100.0), abs=0.1)  # RTL: straight home
    assert p.time_s[4] == pytest.approx(25.0, abs=0.02)  # 100 m at 4 m/s
    # half way up the pass: half the pass sprayed, half its time
    ((lat, lon),) = FRAME.to_geo(np.array([[0.3, 50.0]]))
    sprayed, t = p.at(4, tuple(FRAME.to_local(np.array([[lat, lon]]))[0]))
    assert sprayed == pytest.approx(50.0, abs=0.05) and t == pytest.approx(12.5, abs=0.02)


def job(n: int = 1, tank_l: float | None = 0.5) -> JobPlan:
    plans = tuple(MissionPlan.from_items(mission(100.0 * (k + 1)), FRAME, 5.0, first=1) for k in range(n))
    return JobPlan(FRAME, plans, n > 1, litres_per_m=0.004, tank_l=tank_l)


def fix(x: float, y: float) -> Position:
    ((lat, lon),) = FRAME.to_geo(np.array([[x, y]]))
    return Position(lat, lon)


def test_tracker_on_a_fake_stream():
    tr = Tracker(job())
    tr.feed(Heartbeat(2, 3, 128 | 1, 3), 0.0)
    tr.feed(Current(1, 7), 0.0)
    assert tr.state(0.0).sprayed_pct == 0.0 and tr.state(0.0).litres_left == pytest.approx(0.5)
    tr.feed(Current(4, 7), 1.0)
    tr.feed(fix(0.0, 25.0), 2.0)
    s = tr.state(2.0)
    assert (s.item, s.items) == (4, 7) and s.sprayed_pct == pytest.approx(25.0, abs=0.01)
    assert s.litres_left == pytest.approx(0.5 - 0.004 * 25.0, abs=1e-4)
    assert s.sortie is None and s.sorties is None and not s.done and not s.rtl
    # twice as slow as planned: 12.5 planned s took 25 s, the rest (about 40 s planned) is scaled by 2
    tr.feed(fix(0.0, 50.0), 26.0)
    s = tr.state(26.0)
    left_planned = p_total = tr.job.missions[0].total_s
    left_planned = p_total - 12.5
    assert s.eta_s == pytest.approx(left_planned * 2.0, rel=0.02)
    tr.feed(StatusText("battery empty: RTL"), 27.0)
    assert tr.state(27.0).rtl
    tr.feed(ItemReached(7), 30.0)
    assert tr.state(30.0).done and tr.state(30.0).sprayed_pct == pytest.approx(100.0)


def test_the_last_item_reached_is_the_item_even_when_its_mission_current_is_lost():
    """MISSION_ITEM_REACHED of the last item ends the mission at that item, whatever MISSION_CURRENT
    said last (over UDP it may come late or not at all); an earlier reached item never moves it back."""
    tr = Tracker(job())
    tr.feed(ItemReached(2), 0.0)
    assert tr.state(0.0).item is None  # nothing known of the mission yet
    tr.feed(Current(5, 7), 0.0)
    tr.feed(ItemReached(3), 0.5)
    assert tr.state(0.5).item == 5 and not tr.state(0.5).done
    tr.feed(ItemReached(7), 1.0)
    s = tr.state(1.0)
    assert s.done and (s.item, s.items) == (7, 7) and s.sprayed_pct == pytest.approx(100.0)


def test_a_split_job_knows_the_sortie_by_its_item_count_and_adds_earlier_sorties():
    j = job(2)  # sortie 1 sprays 100 m, sortie 2 200 m; both have 8 items: the count cannot tell them apart
    tr = Tracker(j)
    tr.feed(Current(4, 7), 0.0)
    assert tr.state(0.0).sortie is None
    tr.start_mission(1)  # fly says which
    tr.feed(Current(4, 7), 1.0)
    tr.feed(fix(0.0, 100.0), 2.0)
    s = tr.state(2.0)
    assert (s.sortie, s.sorties) == (2, 2) and s.sprayed_pct == pytest.approx(100.0 * 200.0 / 300.0, abs=0.01)
    assert s.litres_left == pytest.approx(0.5 - 0.4, abs=1e-4)
    other = JobPlan(FRAME, (j.missions[0], MissionPlan.from_items(mission()[:6] + mission()[7:], FRAME, 5.0, 1)), True)
    tr = Tracker(other)
    tr.feed(Current(3, 6), 0.0)  # only sortie 2 ends at seq 6
    assert tr.state(0.0).sortie == 2


def test_without_a_mission_file_only_items():
    tr = Tracker()
    tr.feed(Current(12, 140), 0.0)
    s = tr.state(0.0)
    assert (s.item, s.items, s.sprayed_pct, s.litres_left, s.eta_s) == (12, 140, None, None, None)
    assert s.line() == "item 12/140"


def test_plain_lines_at_most_once_a_second_and_on_each_item():
    buf = io.StringIO()
    out = ProgressOutput(buf, "lines")
    tr = Tracker(job())
    for k in range(100):  # 10 s of telemetry at 10 Hz, the item changing every 0.2 s
        t = k * 0.1
        tr.feed(Current(1 + (k // 2) % 7, 7), t)
        out.show(tr.state(t), t)
    lines = buf.getvalue().splitlines()
    assert 9 <= len(lines) <= 11 and all(line.startswith("item ") for line in lines)


def test_json_lines_carry_the_documented_keys_and_status_texts():
    buf = io.StringIO()
    out = ProgressOutput(buf, "json")
    tr = Tracker(job())
    tr.feed(Current(4, 7), 0.0)
    out.show(tr.state(0.0), 0.0)
    out.text("battery empty: RTL")
    tr.feed(ItemReached(7), 5.0)
    out.end(tr.state(5.0), 5.0)
    rows = [json.loads(line) for line in buf.getvalue().splitlines()]
    assert [r["type"] for r in rows] == ["progress", "status", "progress"]
    assert set(rows[0]) == KEYS and rows[1]["text"] == "battery empty: RTL" and rows[2]["done"]


def test_the_bar_is_rewritten_in_place_and_ends_its_line():
    buf = io.StringIO()
    out = ProgressOutput(buf, "bar")
    tr = Tracker(job())
    for k, t in enumerate((0.0, 0.5, 1.0)):
        tr.feed(Current(4, 7), t)
        tr.feed(fix(0.0, 40.0 * k), t)
        out.show(tr.state(t), t)
    out.end(tr.state(1.0), 1.0)
    text = buf.getvalue()
    assert text.count("\r") >= 3 and text.endswith("\n") and text.count("\n") == 1
    assert "[" + "#" * 19 in text  # 80 % of the pass sprayed: 19 of 24 marks


def test_clock_text():
    assert clock_text(5) == "0:05" and clock_text(125.4) == "2:05" and clock_text(3725) == "1:02:05"


def test_events_from_pymavlink_messages():
    mav = apm.MAVLink(None, 1, 1)
    assert from_mavlink(mav.mission_current_encode(5, 80, 0, 0)) == Current(5, 80)
    assert from_mavlink(mav.mission_item_reached_encode(9)) == ItemReached(9)
    hb = from_mavlink(mav.heartbeat_encode(2, 3, 128 | 1, 6, 4))
    assert hb == Heartbeat(2, 3, 129, 6) and is_rtl(hb) and not is_rtl(Heartbeat(2, 3, 129, 3))
    assert is_rtl(Heartbeat(2, 12, 129, (4 << 16) | (5 << 24))) and not is_rtl(Heartbeat(2, 12, 129, 4 << 16))
    st = from_mavlink(mav.statustext_encode(4, b"battery empty: RTL"))
    assert st == StatusText("battery empty: RTL")
    pos = from_mavlink(mav.global_position_int_encode(0, 305728000, 1143546000, 0, 0, 0, 0, 0, 0))
    assert isinstance(pos, Position) and (pos.lat_deg, pos.lon_deg) == (30.5728, 114.3546)


@pytest.fixture
def split_job(tmp_path):
    text = (ROOT / "missions" / "paper_sec4_flight.toml").read_text()
    path = tmp_path / "job.toml"
    path.write_text(text.replace("[vehicle]\n", "[vehicle]\ntank_l = 0.3\n", 1) + "\n[spray]\nrate_l_ha = 10\n")
    return path


def test_monitor_follows_a_sortie_on_the_simulator_over_udp(split_job, capsys):
    """The one real-socket run of ``monitor``: sortie 1 uploaded by one link, then
    ``gcs-plan monitor MISSION.toml --json`` listening on another while the vehicle flies it."""
    import threading
    import time

    from gcs_planner.mavlink.link import Link
    from gcs_planner.mavlink.protocol import Timing
    from gcs_planner.mavlink.sim.runner import SimConfig, SimVehicle, free_udp_port
    from gcs_planner.mavlink.upload import upload_bundle
    from gcs_planner.pipeline import Stages
    from gcs_planner.spec import load_mission

    spec = load_mission(split_job)
    b = Stages(spec).sortie(1).bundle
    port = free_udp_port()
    cfg = SimConfig(home=(b.home_lat_deg, b.home_lon_deg, b.home_alt_m), speedup=40.0, boot_s=0.0, speed_m_s=4.0)
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", cfg).start()
    codes = []
    try:
        with Link(f"udpout:127.0.0.1:{port}") as link:
            upload_bundle(link, link.find_vehicle(5.0), b, timing=Timing(1.0, 5))
        argv = ["monitor", str(split_job), "--port", f"udpout:127.0.0.1:{port}", "--json", "--until", "60"]
        watcher = threading.Thread(target=lambda: codes.append(main(argv)))
        watcher.start()
        time.sleep(2.5)  # the monitor finds the vehicle (its heartbeat, 1.2 s of listening for others)
        sim.start_mission()
        watcher.join(60)
    finally:
        sim.stop()
    assert codes == [0]
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    prog = [r for r in rows if r["type"] == "progress"]
    assert len(prog) >= 3 and all(set(r) == KEYS for r in prog)
    flying = [r for r in prog if r["item"] is not None]
    assert len(flying) >= 3 and all((r["sortie"], r["sorties"]) == (1, 2) for r in flying)
    assert prog[-1]["done"] and prog[-1]["item"] == prog[-1]["items"] == len(b.mission) - 1
    pct = [r["sprayed_pct"] for r in flying]
    # watched while it sprayed, sortie 1 being about half the job
    assert pct == sorted(pct) and len(set(pct)) >= 2 and 40.0 < pct[-1] < 60.0
    assert flying[0]["litres_left"] > flying[-1]["litres_left"] >= 0.0
    eta = [r["eta_s"] for r in flying]
    assert eta[0] > eta[-1] == 0.0


def test_fly_shows_json_progress_lines_for_every_sortie_on_stderr(tmp_path, capsys):
    # the tank holds 0.02 L more than the plan uses (reserve_l): both sorties fly to their end
    text = (ROOT / "missions" / "paper_sec4_flight.toml").read_text()
    job = tmp_path / "job.toml"
    extra = "[vehicle]\ntank_l = 0.32\nreserve_l = 0.02\n"
    job.write_text(text.replace("[vehicle]\n", extra, 1) + "\n[spray]\nrate_l_ha = 10\n")
    code = main(["fly", str(job), "--json", "--speedup", "200"])
    assert code == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert summary["complete"] and summary["ended_early"] == [] and summary["flown"] == ["sortie_01", "sortie_02"]
    assert summary["sprayed_l"] == pytest.approx(summary["planned_l"], rel=0.03)
    # per hectare of target covered, flown and planned alike: more than the swath's 10 L/ha (edges, zones)
    assert summary["rate_l_ha"] == 10 and 10.0 < summary["planned_l_ha"] < summary["flown_l_ha"] < 13.0
    rows = [json.loads(line) for line in cap.err.splitlines() if line.startswith("{")]
    prog = [r for r in rows if r["type"] == "progress"]
    assert prog and all(set(r) == KEYS for r in prog)
    ends = [r for r in prog if r["done"]]
    assert {r["sortie"] for r in ends} == {1, 2}  # the second sortie's items are reported too
    assert prog[-1]["sprayed_pct"] == 100.0 and prog[-1]["sorties"] == 2


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_planning_stages_are_told_on_a_terminal_only():
    from gcs_planner.cli.stage_lines import stage_line

    tty, piped = _Terminal(), io.StringIO()
    stage_line(tty)("splitting into sorties")
    stage_line(piped)("splitting into sorties")
    assert tty.getvalue() == "gcs-plan: splitting into sorties\n" and piped.getvalue() == ""
    assert ProgressOutput.auto(tty, False).mode == "bar" and ProgressOutput.auto(piped, False).mode == "lines"
    assert ProgressOutput.auto(tty, True).mode == "json"


def test_monitor_sortie_needs_its_mission_file_and_a_sortie_that_exists(split_job, capsys, monkeypatch):
    from gcs_planner import pipeline

    measured, real = [], pipeline.coverage_of  # monitor shows the flight, not the plan's coverage
    monkeypatch.setattr(pipeline, "coverage_of", lambda *a, **k: measured.append(a) or real(*a, **k))
    assert main(["monitor", "--port", "udpout:127.0.0.1:9", "--sortie", "2"]) == 2
    assert "--sortie" in capsys.readouterr().err
    assert main(["monitor", str(split_job), "--port", "udpout:127.0.0.1:9", "--sortie", "3"]) == 2
    assert "expected 1 to 2, got 3" in capsys.readouterr().err
    assert measured == []


def test_the_last_state_is_not_written_twice_when_piped():
    import io
    from types import SimpleNamespace

    from gcs_planner.cli.progress_output import ProgressOutput

    stream = io.StringIO()
    out = ProgressOutput(stream, "lines")
    done = SimpleNamespace(item=9, line=lambda: "item 9/9  done")
    out.show(done, 0.0)
    out.end(done, 0.5)  # the flight ends: its last state is already on screen
    assert stream.getvalue().splitlines() == ["item 9/9  done"]
    out.end(SimpleNamespace(item=9, line=lambda: "item 9/9  done, landed"), 1.0)  # a new state is still written
    assert stream.getvalue().splitlines()[-1] == "item 9/9  done, landed"
