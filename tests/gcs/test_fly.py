"""`cropwing fly` end to end: real sim and autopilot children, the report, replay of its tlog, and no
orphan processes whichever way it ends."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs.mavlink import mavutil
from tests.gcs.gcs_testutil import run_cli


def _children_of(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_gone(pids, timeout=15.0) -> list[int]:
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("fly") / "report"
    run = run_cli("fly", "--out", str(out), "--json", timeout=300)
    return run, out


@pytest.mark.slow
def test_fly_defaults_summary_and_report(flown):
    run, out = flown
    assert run.returncode == 0, run.stderr[-3000:]
    lines = run.stdout.strip().splitlines()
    assert len(lines) == 1, "--json prints exactly one JSON object on stdout"
    result = json.loads(lines[0])
    assert result["mission_complete"] is True
    assert result["lanes_flown"] == result["lanes"] == 8
    assert result["coverage_pct"] is not None
    assert result["wall_time_s"] < 120
    # the plant's battery through the autopilot's BATTERY_STATUS: about 85 W for 209 s of a 4S pack
    assert 4.0 < result["energy_used_wh"] < 6.0 and 90 <= result["battery_remaining_pct"] <= 96
    for name in (
        "flight.tlog",
        "plant.tlog",
        "mission.plan",
        "mission.waypoints",
        "survey.json",
        "trajectory.png",
        "errors.png",
        "commands.png",
        "coverage.png",
        "summary.json",
    ):
        assert (out / name).stat().st_size > 0, name


@pytest.mark.slow
def test_default_field_coverage_is_at_least_99_pct(flown):
    """The issue's acceptance figure; it measures how well the autopilot tracks the lanes."""
    run, _ = flown
    assert run.returncode == 0
    assert json.loads(run.stdout)["coverage_pct"] >= 99.0


@pytest.mark.slow
def test_replay_of_the_fly_tlog_reproduces_the_live_summary(flown):
    run, out = flown
    live = json.loads((out / "summary.json").read_text())
    tlog = json.loads(run.stdout)["tlog"]
    assert tlog == str(out / "vehicle.tlog"), "the summary comes from the onboard full-rate log"
    replay = run_cli("replay", tlog, "--json", "--out", str(out / "replay"))
    assert replay.returncode == 0, replay.stderr
    again = json.loads(replay.stdout)
    again.pop("report")
    assert again == live


@pytest.mark.slow
def test_replay_of_the_gcs_link_tlog_sees_the_same_mission_and_shots(flown):
    _, out = flown
    replay = run_cli("replay", str(out / "flight.tlog"), "--survey", str(out / "survey.json"), "--json")
    assert replay.returncode == 0, replay.stderr
    full, live = json.loads(replay.stdout), json.loads((out / "summary.json").read_text())
    assert full["mission_complete"] and full["lanes"] == live["lanes"]
    assert full["triggers"] == live["triggers"] and full["coverage_pct"] == live["coverage_pct"]


@pytest.mark.slow
def test_fly_a_waypoints_file(tmp_path):
    mission = Path(__file__).parents[1] / "data" / "mission.waypoints"
    run = run_cli("fly", str(mission), "--out", str(tmp_path), "--json", timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout)
    assert result["mission_complete"] and result["lanes_flown"] == 8
    assert result["coverage_pct"] is None, "a .waypoints file has no field outline"


@pytest.mark.slow
def test_fly_tlog_opens_with_pymavlink_and_mavlogdump(flown):
    _, out = flown
    conn = mavutil.mavlink_connection(str(out / "flight.tlog"))
    kinds = set()
    while (msg := conn.recv_match()) is not None:
        kinds.add(msg.get_type())
    assert {"HEARTBEAT", "GLOBAL_POSITION_INT", "MISSION_ITEM_INT", "CAMERA_FEEDBACK"} <= kinds
    beside = Path(sys.executable).parent / "mavlogdump.py"
    tool = str(beside) if beside.exists() else shutil.which("mavlogdump.py")
    dump = subprocess.run(
        [sys.executable, tool, "--types", "MISSION_CURRENT", str(out / "flight.tlog")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert dump.returncode == 0 and "mission_state : 5" in dump.stdout


@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGKILL])
def test_children_end_with_fly_on_ctrl_c_and_kill(tmp_path, how):
    proc = subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "fly", "--out", str(tmp_path), "--speed", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        end = time.monotonic() + 60
        kids: list[int] = []
        while time.monotonic() < end and len(kids) < 2:
            kids = _children_of(proc.pid)
            time.sleep(0.1)
        assert len(kids) == 2, "sim and autopilot started"
        while time.monotonic() < end and not (tmp_path / "flight.tlog").exists():
            time.sleep(0.1)
        time.sleep(1.0)
        os.kill(proc.pid, how)
        proc.wait(timeout=30)
        if how == signal.SIGINT:
            assert proc.returncode == 1
            assert "interrupted" in proc.stderr.read()
        assert _wait_gone(kids) == [], "no orphan sim or autopilot"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--wind", "1,2"], "--wind"),
        (["--speed", "fast"], "'fast'"),
        (["--spread", "2"], "--spread"),
        (["--controller", "mpc"], "'mpc'"),
        (["nowhere.geojson"], "nowhere.geojson"),
        (["--seed", "x"], "'x'"),
        (["--airframe", "cessna"], "'cessna'"),
    ],
)
def test_fly_bad_input(argv, needle, tmp_path):
    run = run_cli("fly", "--out", str(tmp_path / "o"), *argv, timeout=60)
    assert run.returncode == 2 and needle in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists(), "bad input writes nothing"


def test_battery_mah_goes_to_the_sim_child_as_its_pack_and_is_checked(tmp_path):
    import time as clock

    from gcs.inputs import BadInput
    from gcs.runner.hil import sim_argv
    from gcs.runner.settings import parser, settings_from

    def argv(*options):
        args = parser("cropwing fly", "").parse_args(["--out", str(tmp_path / "o"), *options])
        return sim_argv(settings_from(args, clock.localtime()))

    assert "--battery-mah=250.0" in argv("--battery-mah=250")
    assert not any(a.startswith("--battery-mah") for a in argv())  # the airframe's own pack
    with pytest.raises(BadInput, match="--battery-mah"):
        argv("--battery-mah=0")


def test_a_flight_that_cannot_be_flown_ends_in_the_crash_message_exit_1_and_no_traceback(tmp_path):
    # the PID pitch loop with its gain's sign flipped diverges at once: a forced dive into the ground
    run = run_cli(
        *("fly", "--controller", "pid", "--set", "PID_KP_PITCH=5"),
        *("--out", str(tmp_path), "--json", "--timeout", "120"),
        timeout=200,
    )
    assert run.returncode == 1
    assert "Traceback" not in run.stderr
    said = [ln for ln in run.stderr.splitlines() if "crashed at t=" in ln]
    assert len(said) == 1 and "CRASH" in said[0]
    result = json.loads(run.stdout)
    crash = result["crashed"]
    assert result["mission_complete"] is False and crash is not None
    assert 0 < crash["time_s"] < 60 and crash["height_m"] < 15
    sim_log = (tmp_path / "sim.log").read_text()
    assert sum("CRASH at t=" in ln and "ground contact" in ln for ln in sim_log.splitlines()) == 1
    assert "Traceback" not in sim_log + (tmp_path / "autopilot.log").read_text()


def test_a_battery_landing_at_home_ends_fly_at_once_with_where_when_and_why_and_exit_1(tmp_path):
    """Low at 30 mAh used of a 300 mAh pack: the failsafe's RTL lands at home and disarms. `fly` ends
    then (not at its --timeout: the disarmed plant is held, so the sim-time budget never runs out
    either), says where, when and why in one line, exits 1 (the mission is not complete) and its
    --json summary says so: landed, not crashed, not complete."""
    timeout_s = 600.0  # generous: the flight is over long before it
    run = run_cli(
        *("fly", "--battery-mah=300", "--set", "BATT_CAPACITY=300", "--set", "BATT_LOW_MAH=270"),
        *("--set", "BATT_CRT_MAH=0", "--out", str(tmp_path), "--json", "--timeout", f"{timeout_s:g}"),
        timeout=timeout_s + 120,
    )
    assert run.returncode == 1, run.stderr[-3000:]
    assert "Traceback" not in run.stderr and "timeout" not in run.stderr and "sim time" not in run.stderr
    said = [ln for ln in run.stderr.splitlines() if "landed " in ln]
    assert len(said) == 1, run.stderr[-3000:]
    match = re.search(
        r"landed at home after the battery failsafe at t=(\d+) s, mission not complete: item (\d+) of (\d+)",
        said[0],
    )
    assert match, said[0]
    at_s, item, total = (int(g) for g in match.groups())
    assert 0 < item < total
    result = json.loads(run.stdout)
    assert result["mission_complete"] is False and result["crashed"] is None and result["landed"] is True
    landing = result["landing"]
    assert landing["cause"] == "after the battery failsafe" and landing["home_distance_m"] < 100.0
    assert abs(landing["time_s"] - at_s) <= 0.5
    # ended on the landing: the onboard log stops within seconds of it, and well before the timeout
    assert result["flight_time_s"] < landing["time_s"] + 10.0
    assert result["wall_time_s"] < timeout_s
    sim_log = (tmp_path / "sim.log").read_text()
    assert sim_log.count("touchdown at t=") == 1 and "CRASH" not in sim_log
