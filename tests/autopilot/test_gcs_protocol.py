"""The GCS side of a real `cropwing autopilot` process, driven by pymavlink over UDP (no plant)."""

from __future__ import annotations

import math
import time

from pymavlink.dialects.v20 import ardupilotmega as mav

from tests.autopilot.ap_helpers import collect, gcs_connection, wait_msg

LAT0, LON0 = 45.372833, 8.292861


def command(conn, cmd, *params, timeout=3.0):
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    ack = wait_msg(conn, "COMMAND_ACK", timeout, lambda m: m.command == cmd)
    assert ack is not None, f"no COMMAND_ACK for {cmd}"
    return ack


def waypoints(n=4, alt=100.0):
    out = []
    for i in range(n):
        out.append(
            mav.MAVLink_mission_item_int_message(
                1,
                1,
                i,
                3,
                16,
                0,
                1,
                0.0,
                10.0,
                0.0,
                math.nan,
                int((LAT0 + 0.001 * (i // 2)) * 1e7),
                int((LON0 + 0.001 * (i % 2)) * 1e7),
                alt,
                0,
            )
        )
    return out


def upload(conn, items, timeout=5.0):
    """Upload by the protocol a GCS speaks; returns the final MISSION_ACK type."""
    conn.mav.mission_count_send(1, 1, len(items), 0)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = conn.recv_match(
            type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=0.5
        )
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            return m.type
        assert m.get_type() == "MISSION_REQUEST_INT", "vehicle must ask with MISSION_REQUEST_INT"
        assert (m.target_system, m.target_component) == (255, 190)
        it = items[m.seq]
        conn.mav.send(it)
    raise AssertionError("upload timed out")


def download(conn, timeout=5.0):
    conn.mav.mission_request_list_send(1, 1, 0)
    count = wait_msg(conn, "MISSION_COUNT", timeout)
    assert count is not None
    out = []
    for seq in range(count.count):
        conn.mav.mission_request_int_send(1, 1, seq, 0)
        item = wait_msg(conn, "MISSION_ITEM_INT", timeout, lambda m, s=seq: m.seq == s)
        assert item is not None, f"no item {seq}"
        out.append(item)
    conn.mav.mission_ack_send(1, 1, 0, 0)
    return out


def same_items(got, sent):
    assert len(got) == len(sent)
    for a, b in zip(got, sent, strict=True):
        for field in ("seq", "frame", "command", "x", "y", "z", "param1", "param2", "param3"):
            assert getattr(a, field) == getattr(b, field), field
        assert math.isnan(a.param4) == math.isnan(b.param4)


def test_identity_version_and_commands(autopilot):
    proc, port = autopilot()
    conn = gcs_connection(port)
    hb = wait_msg(conn, "HEARTBEAT", 3, lambda m: m.get_srcComponent() == 1)
    assert (hb.autopilot, hb.type, hb.get_srcSystem()) == (3, 1, 1)
    assert hb.base_mode & 1 and hb.custom_mode == 0
    # heard at least once per wall second although there is no plant (no HIL time)
    t0, beats = time.monotonic(), 0
    while time.monotonic() - t0 < 2.5:
        if wait_msg(conn, "HEARTBEAT", 0.3):
            beats += 1
    assert beats >= 2
    ack = command(conn, mav.MAV_CMD_REQUEST_MESSAGE, 148)
    assert ack.result == 0 and (ack.target_system, ack.target_component) == (255, 190)
    ver = wait_msg(conn, "AUTOPILOT_VERSION", 3)
    assert ver is not None and ver.capabilities & (4 | 8 | 8192) == (4 | 8 | 8192)
    assert command(conn, 31999).result == mav.MAV_RESULT_UNSUPPORTED
    # no plant, no position: arming refused with a reason
    assert command(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_DENIED
    assert command(conn, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 74, 100000).result == 0
    assert command(conn, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100000).result == mav.MAV_RESULT_UNSUPPORTED
    # garbage and a truncated frame do not hurt the process
    conn.write(b"\xfd\x09\x00\x00\x00garbage" + bytes(range(40)))
    conn.write(b"\xfd\x1e\x00\x00\x05\xff\xbe\x4c")
    assert command(conn, mav.MAV_CMD_REQUEST_MESSAGE, 148).result == 0
    assert proc.p.poll() is None


def test_params_list_set_ranges_and_persistence(autopilot, tmp_path):
    proc, port = autopilot()
    conn = gcs_connection(port)
    conn.mav.param_request_list_send(1, 1)
    seen = {}
    while True:
        m = wait_msg(conn, "PARAM_VALUE", 2)
        if m is None:
            break
        seen[m.param_id] = m
        if len(seen) == m.param_count:
            break
    assert {"WP_RADIUS", "CTRL_TYPE", "FS_GCS_TIMEOUT", "GUID_PERIOD", "AIRSPEED_CRUISE"} <= set(seen)
    assert seen["CTRL_TYPE"].param_type == mav.MAV_PARAM_TYPE_INT32
    conn.mav.param_set_send(1, 1, b"WP_RADIUS", 25.0, mav.MAV_PARAM_TYPE_REAL32)
    echo = wait_msg(conn, "PARAM_VALUE", 3, lambda m: m.param_id == "WP_RADIUS")
    assert echo.param_value == 25.0
    conn.mav.param_set_send(1, 1, b"WP_RADIUS", 5000.0, mav.MAV_PARAM_TYPE_REAL32)
    got = collect(conn, ["PARAM_VALUE", "STATUSTEXT"], 1.5)
    assert [m.param_value for m in got if m.get_type() == "PARAM_VALUE"] == [25.0]
    texts = [m.text for m in got if m.get_type() == "STATUSTEXT" and "WP_RADIUS" in m.text]
    assert texts and "5000" in texts[0]
    proc.stop()
    proc, port = autopilot(gcs_port=port)
    hb = wait_msg(conn, "HEARTBEAT", 5)
    assert hb is not None, proc.stderr  # the new process, from its new port
    conn.mav.param_request_read_send(1, 1, b"WP_RADIUS", -1)
    again = wait_msg(conn, "PARAM_VALUE", 5, lambda m: m.param_id == "WP_RADIUS")
    assert again.param_value == 25.0


def test_mission_round_trip_failed_upload_and_restart(autopilot):
    proc, port = autopilot()
    conn = gcs_connection(port)
    sent = waypoints(4)
    assert upload(conn, sent) == mav.MAV_MISSION_ACCEPTED
    same_items(download(conn), sent)
    # an upload with a bad frame is refused with the proper result; the old mission stays
    bad = waypoints(3)
    bad[1] = mav.MAVLink_mission_item_int_message(
        1, 1, 1, 99, 16, 0, 1, 0, 0, 0, 0, bad[1].x, bad[1].y, 50, 0
    )
    assert upload(conn, bad) == mav.MAV_MISSION_UNSUPPORTED_FRAME
    same_items(download(conn), sent)
    # a DO_JUMP to nowhere fails the whole-mission check after the last item
    jump = waypoints(2) + [
        mav.MAVLink_mission_item_int_message(1, 1, 2, 2, 177, 0, 1, 9, 1, 0, 0, 0, 0, 0, 0)
    ]
    assert upload(conn, jump) == mav.MAV_MISSION_INVALID_PARAM1
    # an unknown NAV command and an unknown DO command are unsupported, NaN where a number is meant is
    # an invalid param; the stored mission stays each time
    nav = waypoints(1) + [
        mav.MAVLink_mission_item_int_message(1, 1, 1, 3, 84, 0, 1, 0, 0, 0, 0, sent[0].x, sent[0].y, 50, 0)
    ]
    assert upload(conn, nav) == mav.MAV_MISSION_UNSUPPORTED
    unknown_do = waypoints(1) + [
        mav.MAVLink_mission_item_int_message(1, 1, 1, 2, 31000, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)
    ]
    assert upload(conn, unknown_do) == mav.MAV_MISSION_UNSUPPORTED
    nan_speed = waypoints(1) + [
        mav.MAVLink_mission_item_int_message(1, 1, 1, 2, 178, 0, 1, 0, float("nan"), -1, 0, 0, 0, 0, 0)
    ]
    assert upload(conn, nan_speed) == mav.MAV_MISSION_INVALID_PARAM2
    nan_hold = waypoints(2)
    w = nan_hold[1]
    nan_hold[1] = mav.MAVLink_mission_item_int_message(
        1, 1, 1, w.frame, 16, 0, 1, float("inf"), 0, 0, float("nan"), w.x, w.y, w.z, 0
    )
    assert upload(conn, nan_hold) == mav.MAV_MISSION_INVALID_PARAM1
    same_items(download(conn), sent)
    # fence and rally: answered with count 0
    for mtype in (1, 2):
        conn.mav.mission_request_list_send(1, 1, mtype)
        c = wait_msg(conn, "MISSION_COUNT", 3, lambda m, t=mtype: m.mission_type == t)
        assert c is not None and c.count == 0
    # the mission survives a restart
    proc.stop()
    proc, port = autopilot(gcs_port=port)
    assert wait_msg(conn, "HEARTBEAT", 5) is not None
    same_items(download(conn), sent)
    # clear
    conn.mav.mission_clear_all_send(1, 1, 0)
    assert wait_msg(conn, "MISSION_ACK", 3).type == 0
    assert download(conn) == []


def test_modes_without_plant(autopilot):
    proc, port = autopilot()
    conn = gcs_connection(port)
    assert upload(conn, waypoints(3)) == 0
    conn.mav.set_mode_send(1, 1, 12)  # SET_MODE message: LOITER
    hb = wait_msg(conn, "HEARTBEAT", 3, lambda m: m.custom_mode == 12)
    assert hb is not None
    assert command(conn, mav.MAV_CMD_DO_SET_MODE, 1, 10).result == 0
    assert wait_msg(conn, "HEARTBEAT", 3, lambda m: m.custom_mode == 10) is not None
    assert command(conn, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == 0
    assert wait_msg(conn, "HEARTBEAT", 3, lambda m: m.custom_mode == 11) is not None
    assert command(conn, mav.MAV_CMD_DO_SET_MODE, 1, 77).result == mav.MAV_RESULT_DENIED


def test_cli_help_and_bad_input():
    import subprocess
    import sys as _sys

    run = [_sys.executable, "-m", "gcs.cli", "autopilot"]
    out = subprocess.run(run + ["--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "--signing-key" in out.stdout
    cases = (
        (["--sim", "udp:nowhere"], "udp:nowhere"),
        (["--gcs", "udpout:127.0.0.1:99999"], "99999"),
        (["--set", "WP_RADIUS=5000"], "5000"),
        (["--set", "NOPE=1"], "NOPE"),
    )
    for bad, word in cases:
        out = subprocess.run(run + bad, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and word in out.stderr and out.stderr.count("\n") == 1, (bad, out.stderr)


def test_stream_rates_by_request_data_stream_and_message_interval(autopilot):
    proc, port = autopilot()
    conn = gcs_connection(port)
    # no plant: HIL time stands still, so streams run on the wall clock
    before = len(collect(conn, ["SYS_STATUS"], 2.0))
    conn.mav.request_data_stream_send(1, 1, 1, 10, 1)  # EXTENDED_STATUS at 10 Hz
    time.sleep(0.3)
    after = len(collect(conn, ["SYS_STATUS"], 2.0))
    assert before <= 3 and after >= 12
    ack = command(conn, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 1, -1)  # SYS_STATUS off
    assert ack.result == 0
    time.sleep(0.3)
    assert collect(conn, ["SYS_STATUS"], 1.5) == []
