"""PARAM_SET with a read-back of each value, on the fake clock: loss, duplicates, refusals, unknown
names; and once over a real UDP socket against the built-in simulator (``upload --set-params``)."""

from __future__ import annotations

import json

import pytest

from gcs_planner.cli import main
from gcs_planner.errors import LinkTimeout, ParamRejected
from gcs_planner.mavlink.messages import ParamSet, ParamValue
from gcs_planner.mavlink.params import ParamChange, ParamType, ParamWrite, write_params
from gcs_planner.mavlink.protocol import Timing
from gcs_planner.mavlink.session import find_vehicle
from gcs_planner.mavlink.sim.loopback import Loopback
from gcs_planner.mavlink.sim.mission_server import MissionServer
from gcs_planner.mavlink.sim.runner import SimConfig, SimVehicle, free_udp_port
from gcs_planner.mavlink.sim.vehicle import VehicleCore
from gcs_planner.mission.items import Cmd, Frame, item
from gcs_planner.mission.profiles import PROFILES
from tests.conftest import ROOT

T = Timing(0.5, 4)
SPRAYER = [
    ParamChange("SPRAY_ENABLE", 1, ParamType.INT8),
    ParamChange("SPRAY_PUMP_RATE", 7.35, ParamType.REAL32),
    ParamChange("SPRAY_SPEED_MIN", 215, ParamType.REAL32),
    ParamChange("SPRAY_PUMP_MIN", 0, ParamType.INT8),
]


def ardupilot(**kw):
    home = item(0, Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, x=473977420, y=85455940, z=488.0)
    server = MissionServer(PROFILES["ardupilot"], home, {0: 650, 1: 70, 2: 10})
    return VehicleCore(server)


def connect(v, **kw):
    lb = Loopback([v], **kw)
    return lb, find_vehicle(lb, 5.0)


def sets(lb):
    return [rx.msg for rx in lb.sent if isinstance(rx.msg, ParamSet)]


def test_every_value_is_set_and_read_back_and_nothing_else_is_written():
    v = ardupilot()
    before = dict(v.server.params)
    lb, found = connect(v)
    results = write_params(lb, found, SPRAYER, T)
    assert [r.name for r in results] == [c.name for c in SPRAYER]
    assert v.server.params["SPRAY_ENABLE"][0] == 1 and v.server.params["SPRAY_SPEED_MIN"][0] == 215
    assert v.server.params["SPRAY_PUMP_RATE"][0] == pytest.approx(7.35, rel=1e-7)  # float32
    assert v.server.params["SPRAY_SPINNER"] == before["SPRAY_SPINNER"]  # not asked: untouched
    # SPRAY_PUMP_MIN already 0: read, not written
    assert [m.name for m in sets(lb)] == ["SPRAY_ENABLE", "SPRAY_PUMP_RATE", "SPRAY_SPEED_MIN"]
    assert [r.changed for r in results] == [True, True, True, False]


def test_a_second_run_writes_nothing():
    v = ardupilot()
    lb, found = connect(v)
    write_params(lb, found, SPRAYER, T)
    n = len(sets(lb))
    results = write_params(lb, found, SPRAYER, T)
    assert len(sets(lb)) == n and not any(r.changed for r in results)


@pytest.mark.parametrize("seed", range(4))
def test_loss_and_duplicates_are_retried_to_the_same_end(seed):
    v = ardupilot()
    lb, found = connect(v, loss=0.3, duplicate=0.3, seed=seed)
    write_params(lb, found, SPRAYER, Timing(0.5, 12))
    assert {n: v.server.params[n][0] for n in ("SPRAY_ENABLE", "SPRAY_SPEED_MIN", "SPRAY_PUMP_MIN")} == {
        "SPRAY_ENABLE": 1,
        "SPRAY_SPEED_MIN": 215,
        "SPRAY_PUMP_MIN": 0,
    }


def test_a_lost_read_back_is_asked_again():
    v = ardupilot()
    lb, found = connect(v)
    dropped = []

    def tamper(rx, party):
        if isinstance(rx.msg, ParamValue) and rx.msg.name == "SPRAY_PUMP_RATE" and rx.msg.value != 10 and not dropped:
            dropped.append(rx.msg)
            return 0
        return None

    lb.tamper = tamper
    results = write_params(lb, found, SPRAYER, T)
    assert dropped and results[1].after == pytest.approx(7.35, rel=1e-7)
    assert sum(m.name == "SPRAY_PUMP_RATE" for m in sets(lb)) == 2  # resent after the timeout


def test_a_doubled_answer_to_the_read_is_not_taken_for_a_refusal():
    """The read's PARAM_VALUE (old value) arriving twice, the second after our PARAM_SET."""
    v = ardupilot()
    lb, found = connect(v, latency_s=0.002)

    def tamper(rx, party):
        m = rx.msg
        return 2 if isinstance(m, ParamValue) and m.name == "SPRAY_PUMP_RATE" and m.value == 10 else None

    lb.tamper = tamper
    results = write_params(lb, found, SPRAYER, T)
    assert results[1].before == 10 and results[1].after == pytest.approx(7.35, rel=1e-7)


def test_a_refused_write_names_the_parameter():
    v = ardupilot()
    v.server.read_only.add("SPRAY_PUMP_RATE")
    lb, found = connect(v)
    with pytest.raises(
        ParamRejected,
        match=r"^parameter SPRAY_PUMP_RATE: set to 7.35, the vehicle keeps 10 .*"
        r"\(SPRAY_ENABLE changed before it\)$",
    ):
        write_params(lb, found, SPRAYER, T)
    assert v.server.params["SPRAY_SPEED_MIN"][0] == 100  # not reached


def test_another_value_in_the_read_back_is_an_error_at_once():
    machine = ParamWrite([ParamChange("SPRAY_SPINNER", 1500, ParamType.INT16)], T)
    machine.start(0.0)
    out = machine.receive(ParamValue("SPRAY_SPINNER", 1300, 4), 0.1)
    assert out == [ParamSet("SPRAY_SPINNER", 1500.0, 4)]
    machine.receive(ParamValue("SPRAY_SPINNER", 2000, 4), 0.2)
    assert machine.done and isinstance(machine.error, ParamRejected)
    assert str(machine.error).startswith("parameter SPRAY_SPINNER: set to 1500, the vehicle holds 2000")


def test_an_unknown_parameter_times_out_naming_it():
    v = ardupilot()
    lb, found = connect(v)
    with pytest.raises(LinkTimeout, match=r"^parameter SPRAY_NOZZLE: no PARAM_VALUE after 4 retries"):
        write_params(lb, found, [ParamChange("SPRAY_NOZZLE", 1, ParamType.INT8)], T)


def test_hidden_until_enabled_as_ardupilot_does():
    """ArduPilot hides SPRAY_* while SPRAY_ENABLE is 0: setting the rate first fails, naming it."""
    v = ardupilot()
    lb, found = connect(v)
    with pytest.raises(LinkTimeout, match="SPRAY_PUMP_RATE"):
        write_params(lb, found, SPRAYER[1:2], T)
    assert lb.t < 10.0  # (retries + 1) x timeout, on the fake clock


def test_other_parameters_and_strays_are_ignored():
    machine = ParamWrite(SPRAYER[:1], T)
    machine.start(0.0)
    assert machine.receive(ParamValue("SPRAY_PUMP_RATE", 3, 9), 0.1) == []
    assert machine.receive(ParamValue("SPRAY_ENABLE", 1, 2), 0.2) == []  # already so
    assert machine.done and machine.error is None and not machine.results[0].changed


# -- the command line, once over a real UDP socket --------------------------------------------------
def job(tmp_path, extra="", autopilot=None):
    text = (ROOT / "missions" / "pond.toml").read_text()
    text += "\n[spray]\nrate_l_ha = 10\npump_max_l_min = 4\n" + extra
    if autopilot:
        text = text.replace("[mission]\n", f'[mission]\nautopilot = "{autopilot}"\n')
        text = text.replace("[vehicle]\n", "[vehicle]\nspray_output = { actuator = 1 }\n")
    path = tmp_path / "job.toml"
    path.write_text(text)
    return path


def test_upload_set_params_against_the_simulator(tmp_path, capsys):
    port = free_udp_port()
    sim = SimVehicle(f"udpin:127.0.0.1:{port}", SimConfig(boot_s=0.0)).start()
    try:
        path = job(tmp_path, "spinner_pwm = 1600\n")
        code = main(["upload", str(path), "--port", f"udpout:127.0.0.1:{port}", "--set-params", "--json"])
        out = json.loads(capsys.readouterr().out)
        assert code == 0 and out["verified"]
        got = {p["name"]: p["after"] for p in out["params"]}
        assert got["SPRAY_ENABLE"] == 1 and got["SPRAY_SPINNER"] == 1600
        held = {n: v for n, (v, _) in sim.server.params.items()}
        assert held["SPRAY_PUMP_RATE"] == pytest.approx(got["SPRAY_PUMP_RATE"])
    finally:
        sim.stop()


def test_set_params_on_px4_is_refused_in_one_line_before_any_link(tmp_path, capsys):
    path = job(tmp_path, autopilot="px4")
    assert main(["upload", str(path), "--port", "udpout:127.0.0.1:9", "--set-params"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("gcs-plan: error: ") and "px4 has no AC_Sprayer parameters" in err[-1]


def test_set_params_without_a_pump_flow_names_the_key(tmp_path, capsys):
    path = job(tmp_path)
    path.write_text(path.read_text().replace("pump_max_l_min = 4\n", ""))
    assert main(["upload", str(path), "--port", "udpout:127.0.0.1:9", "--set-params"]) == 2
    assert "[spray] pump_max_l_min: missing" in capsys.readouterr().err
