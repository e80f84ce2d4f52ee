"""`cropwing sim` as a process: the HIL lockstep link over real TCP (and a pty serial line)."""

from __future__ import annotations

import json
import math
import os
import random
import select
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

FAST = ("--listen", "tcp:127.0.0.1:0", "--speed", "max")


def _types(msgs):
    return [m.get_type() for m in msgs]


def test_lockstep_ticks_rise_by_exactly_the_board_period(sim_process, hil_client):
    sim = sim_process(*FAST)
    client = hil_client(sim.wait_ready())
    # nothing is sent before the client's first HEARTBEAT
    ready, _, _ = select.select([client.sock], [], [], 0.3)
    assert not ready
    client.heartbeat()
    for k in range(40):
        msgs = client.next_tick()
        expected = ["HIL_STATE_QUATERNION", "HIL_SENSOR"]
        if k % 2 == 0:
            # 10 Hz GPS at the 20 Hz board rate, the power module's BATTERY_STATUS with it
            expected = ["HIL_GPS", "BATTERY_STATUS", *expected]
        assert _types(msgs) == expected
        assert {m.time_usec for m in msgs if m.get_type() != "BATTERY_STATUS"} == {k * 50_000}
        sensor, state = msgs[-1], msgs[-2]
        assert sensor.id == 0 and sensor.fields_updated == 0x1FFF
        assert sensor.zacc == pytest.approx(-9.8, abs=0.5)
        assert state.true_airspeed == pytest.approx(1350, abs=20)
        assert state.alt == pytest.approx(230_000, abs=1000)  # mm AMSL: 100 m above the 130 m home
        assert msgs[0].get_srcComponent() == 51
        client.actuators(sensor.time_usec)


def test_board_period_is_configurable(sim_process, hil_client):
    sim = sim_process(*FAST, "--board-period", "0.1")
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    times = []
    for _ in range(10):
        t = client.next_tick()[-1].time_usec
        times.append(t)
        client.actuators(t)
    assert np.all(np.diff(times) == 100_000)


def _record(sim_process, hil_client, seed: int, ticks: int = 120) -> bytes:
    sim = sim_process(
        *FAST, "--seed", str(seed), "--turbulence", "moderate", "--disturbance", "paper", "--spread", "0.1"
    )
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    for k in range(ticks):
        t = client.next_tick()[-1].time_usec
        d = 0.08 if (k // 10) % 2 else -0.08  # a deterministic roll doublet train
        client.actuators(t, -0.5259 + d, -0.5259 - d, 0.8)
    raw = bytes(client.raw)
    client.close()
    sim.stop()
    return raw


def test_same_seed_gives_a_byte_identical_sensor_stream(sim_process, hil_client):
    a = _record(sim_process, hil_client, seed=11)
    b = _record(sim_process, hil_client, seed=11)
    c = _record(sim_process, hil_client, seed=12)
    assert len(a) > 10_000
    assert a == b
    assert a != c


def test_random_bytes_mid_run_do_not_break_the_link(sim_process, hil_client):
    sim = sim_process(*FAST, "--resend", "0.3")
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    rng = random.Random(2)
    last = None
    fresh = 0
    while fresh < 150:
        t = client.next_tick(timeout=10)[-1].time_usec
        if last is not None:
            assert t in (last, last + 50_000), (last, t)  # a re-sent tick repeats; none is skipped
        fresh += t != last
        last = t
        if fresh == 50 and t != 0:
            client.send(bytes(rng.getrandbits(8) for _ in range(10_000)))
        client.actuators(t)
    assert sim.proc.poll() is None
    rc, err = sim.stop()
    assert rc == 0
    bad = int(err.split("bad frames ")[1].split(",")[0])
    assert bad > 0


def test_unexpected_truncated_and_nan_input_is_counted_and_ignored(sim_process, hil_client):
    sim = sim_process(*FAST, "--resend", "0.3")
    client = hil_client(sim.wait_ready())
    client.send(b"\xfd\x09garbage-before-heartbeat")
    client.heartbeat()
    mav = client.mav
    t = client.next_tick()[-1].time_usec
    client.send(mav.param_request_list_encode(1, 1).pack(mav))
    client.send(mav.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav))
    nan_frame = mav.hil_actuator_controls_encode(t, [math.nan] * 16, 129, 1).pack(mav)
    client.send(nan_frame)
    t2 = client.next_tick()[-1].time_usec
    assert t2 == t + 50_000  # the NaN answer advanced time; the plant held the last good command
    frame = client.actuators(t2)
    client.send(frame[: len(frame) // 2])  # a stale duplicate cut short
    times = []
    for _ in range(5):
        t3 = client.next_tick(timeout=10)[-1].time_usec
        times.append(t3)
        client.actuators(t3)
    assert times[-1] >= t2 + 3 * 50_000
    rc, err = sim.stop()
    assert rc == 0
    assert "unexpected 2," in err and "bad controls 1," in err, err


def test_a_client_can_disconnect_and_reconnect(sim_process, hil_client):
    sim = sim_process(*FAST)
    port = sim.wait_ready()
    a = hil_client(port)
    a.heartbeat()
    for _ in range(20):
        a.actuators(a.next_tick()[-1].time_usec)
    a.next_tick()  # the 21st tick goes unanswered
    a.close()
    b = hil_client(port)
    b.heartbeat()
    msgs = b.next_tick()
    assert msgs[-1].time_usec == 20 * 50_000  # the same tick again: physics waited
    b.actuators(msgs[-1].time_usec)
    assert b.next_tick()[-1].time_usec == 21 * 50_000
    assert sim.proc.poll() is None


def test_speed_factor_paces_to_wall_clock(sim_process, hil_client):
    sim = sim_process("--listen", "tcp:127.0.0.1:0", "--speed", "4")
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    client.actuators(client.next_tick()[-1].time_usec)
    start = time.monotonic()
    for _ in range(20):  # 1 s of sim time
        client.actuators(client.next_tick()[-1].time_usec)
    elapsed = time.monotonic() - start
    # paced, not free-running (20 unpaced ticks take ~10 ms); the exact pacing is tests/sim/test_pacer.py
    # on a stepped clock, since a shared machine's wall clock can make any tight bound fail
    assert elapsed >= 0.1


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_duration_and_ground_truth_log_with_the_spread(sim_process, hil_client, tmp_path, suffix):
    log = tmp_path / f"truth{suffix}"
    sim = sim_process(*FAST, "--duration", "2", "--spread", "0.1", "--seed", "3", "--log", str(log))
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    with pytest.raises(ConnectionError):
        while True:
            client.actuators(client.next_tick(timeout=10)[-1].time_usec)
    assert sim.proc.wait(timeout=20) == 0
    if suffix == ".csv":
        lines = log.read_text().splitlines()
        pairs = [ln[2:].split(": ", 1) for ln in lines if ln[0] == "#"]
        meta = {k: json.loads(v) for k, v in pairs}
        rows = [ln for ln in lines if ln[0] != "#"][1:]
        times = [float(r.split(",")[0]) for r in rows]
    else:
        with np.load(log) as z:
            meta = json.loads(str(z["meta"]))
            times = list(z["data"][:, 0])
            assert list(z["columns"])[:4] == ["time_s", "north_m", "east_m", "altitude_m"]
    factors = meta["spread_factors"]
    assert meta["seed"] == 3 and all(0.9 <= factors[k] <= 1.1 for k in ("airspeed", "mass", "inertia"))
    assert factors["mass"] != 1.0
    assert times[0] == 0.0 and times[-1] == pytest.approx(2.0) and len(times) == 41


def test_serial_link_on_a_pty(sim_process):
    master, slave = os.openpty()
    try:
        sim = sim_process("--serial", f"{os.ttyname(slave)}:115200", "--speed", "max")
        sim.wait_ready()
        mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        mav.robust_parsing = True
        os.write(master, mav.heartbeat_encode(1, 0, 0, 0, 0).pack(mav))
        times, pending, end = [], [], time.monotonic() + 30
        while len(times) < 10 and time.monotonic() < end:
            ready, _, _ = select.select([master], [], [], 1.0)
            if ready:
                pending.extend(mav.parse_buffer(os.read(master, 65536)) or [])
            while pending:
                m = pending.pop(0)
                if m.get_type() == "HIL_SENSOR":
                    times.append(m.time_usec)
                    answer = mav.hil_actuator_controls_encode(m.time_usec, [0.0] * 16, 129, 1)
                    os.write(master, answer.pack(mav))
        assert times == [k * 50_000 for k in range(10)]
    finally:
        os.close(master)
        os.close(slave)


def _sim_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", "sim", *args], capture_output=True, text=True, timeout=60
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--wind", "1,2"], "'1,2'"),
        (["--listen", "udp:127.0.0.1:5"], "udp:127.0.0.1:5"),
        (["--speed", "fast"], "fast"),
        (["--turbulence", "hurricane"], "hurricane"),
        (["--board-period", "0.033"], "0.033"),
        (["--home", "95,8,100"], "95"),
        (["--log", "out.txt"], "out.txt"),
        (["--signing-key", "no-such-key.txt"], "no-such-key.txt"),
    ],
)
def test_bad_server_options_exit_2_naming_the_value(args, needle):
    r = _sim_cli(
        *args,
        "--listen" if "--listen" not in args else "--seed",
        "tcp:127.0.0.1:0" if "--listen" not in args else "1",
    )
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and r.stderr.strip().count("\n") == 0


def test_bad_airframe_file_names_field_and_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[airframe]\nname = 'x'\n")
    r = _sim_cli("--airframe", str(bad), "--listen", "tcp:127.0.0.1:0")
    assert r.returncode == 2 and "bad.toml" in r.stderr and "description" in r.stderr


def test_port_in_use_is_a_failure_not_a_crash():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        r = _sim_cli("--listen", f"tcp:127.0.0.1:{s.getsockname()[1]}")
    assert r.returncode == 1 and "cannot open the link" in r.stderr
    assert _sim_cli("--help").returncode == 0


def test_well_framed_random_actuator_payloads_never_crash_the_sim(sim_process, hil_client):
    from sim import mavframe as mf

    sim = sim_process(*FAST, "--resend", "0.3")
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    t = client.next_tick()[-1].time_usec
    enc, rng = mf.Encoder(1, 1), random.Random(9)
    # CRC-valid frames whose payloads are random bytes: NaN, inf, huge and denormal controls, odd times
    for _ in range(300):
        client.send(enc.frame(mf.MSG_HIL_ACTUATOR_CONTROLS, bytes(rng.getrandbits(8) for _ in range(81))))
    client.actuators(t)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        msgs = client.next_tick(timeout=10)
        if msgs[-1].time_usec > t:
            break
    assert msgs[-1].time_usec > t
    assert sim.proc.poll() is None
    rc, err = sim.stop()
    assert rc == 0 and "bad controls" in err
