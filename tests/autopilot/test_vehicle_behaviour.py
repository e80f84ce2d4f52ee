"""Vehicle behaviour with the plant: lockstep determinism, failsafes, transports, tlog, PX4 identity."""

from __future__ import annotations

import sys
import time

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav

from tests.autopilot.ap_helpers import collect, gcs_connection, read_truth, wait_msg


def _fly_for(sim, autopilot, tmp_path, name, seconds):
    truth = tmp_path / f"{name}.csv"
    sim_proc, sim_port = sim(
        "--disturbance",
        "paper",
        "--spread",
        "0.1",
        "--seed",
        "7",
        "--turbulence",
        "light",
        "--duration",
        str(seconds),
        "--log",
        str(truth),
    )
    ap, port = autopilot("--seed", "7", sim=f"tcp:127.0.0.1:{sim_port}", state_dir=tmp_path / name)
    conn = gcs_connection(port)
    # a loiter keeps the aircraft turning, which exercises every loop
    conn.set_mode("LOITER")
    assert wait_msg(conn, "HEARTBEAT", 5, lambda h: h.custom_mode == 12) is not None
    time.sleep(0.5)  # disarmed, the plant clock is held: waiting here must not change the flight
    conn.arducopter_arm()
    sim_proc.p.wait(60)
    conn.close()
    ap.stop()
    return read_truth(truth)


def test_same_seed_same_trajectory(sim, autopilot, tmp_path):
    a = _fly_for(sim, autopilot, tmp_path, "a", 60)
    b = _fly_for(sim, autopilot, tmp_path, "b", 60)
    assert len(a) == len(b) and len(a) >= 1000
    for column in ("north_m", "east_m", "altitude_m", "roll_rad", "elevon_right_rad", "throttle"):
        assert np.array_equal(a[column], b[column]), column
    # and it did fly: the loiter turned the aircraft through more than a half circle
    assert np.ptp(np.unwrap(a["course_rad"])) > np.pi


def test_gcs_heartbeat_loss_rtl_and_plant_loss_reported(sim, autopilot, tmp_path):
    sim_proc, sim_port = sim()
    ap, port = autopilot("--set", "FS_GCS_TIMEOUT=1", sim=f"tcp:127.0.0.1:{sim_port}")
    conn = gcs_connection(port)
    for _ in range(3):
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
        time.sleep(0.2)
    conn.set_mode("LOITER")
    conn.arducopter_arm()
    assert wait_msg(conn, "HEARTBEAT", 5, lambda h: h.base_mode & 128) is not None
    # heartbeats stop: within the 1 s timeout (wall clock) plus a margin the vehicle goes RTL
    got = collect(conn, ["HEARTBEAT", "STATUSTEXT"], 3.0)
    assert any(m.get_type() == "HEARTBEAT" and m.custom_mode == 11 for m in got)
    assert any(m.get_type() == "STATUSTEXT" and "GCS heartbeat lost" in m.text for m in got)
    # the plant goes away: reported, health cleared, the autopilot keeps running
    sim_proc.stop()
    # (on a loaded machine a stall may already have counted as a loss and a recovery: what matters is
    # that the loss is the last word and the health follows it)
    texts, cleared = [], False
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not cleared:
        m = wait_msg(conn, ["SYS_STATUS", "STATUSTEXT"], 1)
        if m is None:
            continue
        if m.get_type() == "STATUSTEXT" and "plant link" in m.text:
            texts.append(m.text)
        elif m.get_type() == "SYS_STATUS" and texts and "lost" in texts[-1]:
            cleared = not m.onboard_control_sensors_health & 32
    assert cleared, texts
    assert ap.p.poll() is None


def test_tcpin_and_udpin_links_answer_their_senders(autopilot, procs):
    ap, _ = autopilot("--link", "tcpin:127.0.0.1:0", "--link", "udpin:127.0.0.1:0")
    links = ap.stderr.split("links=")[1].split()[0].split(",")
    ports = dict(link.split(":")[0::2] for link in links)
    for url in (f"tcp:127.0.0.1:{ports['tcpin']}", f"udpout:127.0.0.1:{ports['udpin']}"):
        conn = mavutil.mavlink_connection(
            url, source_system=255, source_component=190, dialect="ardupilotmega"
        )
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert conn.wait_heartbeat(timeout=5) is not None, url
        conn.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
        ack = wait_msg(conn, "COMMAND_ACK", 3)
        assert ack is not None and ack.result == 0 and ack.target_system == 255, url
        conn.close()


def test_px4_identity(autopilot):
    ap, port = autopilot("--identity", "px4")
    conn = gcs_connection(port)
    hb = wait_msg(conn, "HEARTBEAT", 3)
    assert hb.autopilot == 12 and hb.custom_mode == 0x00010000  # MANUAL
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 4, 3, 0, 0, 0, 0)  # AUTO.LOITER
    assert wait_msg(conn, "HEARTBEAT", 3, lambda h: h.custom_mode == 0x03040000) is not None
    conn.mav.param_request_read_send(1, 1, b"CTRL_TYPE", -1)
    value = wait_msg(conn, "PARAM_VALUE", 3)
    # PX4 encodes integers bytewise in the float field
    assert value.param_type == mav.MAV_PARAM_TYPE_INT32
    assert np.frombuffer(np.float32(value.param_value).tobytes(), np.int32)[0] == 1  # pid


def test_signing_accepts_only_signed_frames(autopilot, tmp_path):
    import hashlib

    key_file = tmp_path / "key.txt"
    key_file.write_text("cropwing test passphrase\n")
    ap, port = autopilot("--signing-key", str(key_file))
    assert "signing=on" in ap.stderr
    conn = gcs_connection(port)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "COMMAND_ACK", 2) is None  # unsigned: dropped
    conn.setup_signing(hashlib.sha256(b"cropwing test passphrase").digest(), sign_outgoing=True)
    conn.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    ack = wait_msg(conn, "COMMAND_ACK", 3)
    assert ack is not None and ack.result == 0
    assert conn.mav.signing.goodsig_count > 0  # and the vehicle's frames carry a valid signature
    bad = tmp_path / "empty.txt"
    bad.write_text("")
    import subprocess

    out = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "autopilot", "--signing-key", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and "empty.txt" in out.stderr
