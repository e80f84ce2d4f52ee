"""`cropwing fly --signing-key`: the autopilot child signs, the runner's own link signs with the same key
file, the flight completes and its summary holds; during it, unsigned commands from another socket
(pymavlink, on a second autopilot link ``--link``) are refused while a signed one is answered."""

from __future__ import annotations

import hashlib
import time

import pytest
from pymavlink import mavutil

from mavwire.dialect import mav
from tests.gcs.fuzz_link import short_mission, start_fly, vehicle_changes
from tests.gcs.gcs_testutil import run_cli

PASSPHRASE = "cropwing signed flight"
LOITER = 12


def _peer(port: int, secret: bytes | None):
    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=255, source_component=191, dialect="ardupilotmega"
    )
    if secret is not None:
        conn.setup_signing(secret, sign_outgoing=True)
    return conn


def _replies(conn, timeout: float) -> list:
    out, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["COMMAND_ACK", "MISSION_ACK", "PARAM_VALUE"], blocking=True, timeout=0.05)
        if m is not None:
            out.append(m)
    return out


@pytest.mark.slow
def test_a_signed_flight_completes_and_refuses_unsigned_commands_from_another_socket(tmp_path):
    key = tmp_path / "key.txt"
    key.write_text(PASSPHRASE + "\n")
    secret = hashlib.sha256(PASSPHRASE.encode()).digest()
    fly = start_fly(tmp_path / "out", str(short_mission(tmp_path)), "--controller", "pid", signing_key=key)
    signed, intruder = _peer(fly.link_port, secret), _peer(fly.link_port, None)
    try:
        # the signed request goes first and its answer is read after the flight (it waits in the
        # socket): the intruder's loop starts at once, so it runs while flying however fast the flight
        signed.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
        refused_while_flying = 0
        while fly.running:
            intruder.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, LOITER, 0, 0, 0, 0, 0)
            intruder.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0)
            intruder.mav.mission_clear_all_send(1, 1, 0)
            intruder.mav.param_set_send(1, 1, b"AIRSPEED_CRUISE", 20.0, 9)
            assert _replies(intruder, 0.2) == []
            refused_while_flying += 1
        answered = [m for m in _replies(signed, 1.0) if m.get_type() == "COMMAND_ACK"]
    finally:
        signed.close()
        intruder.close()
    status, summary, stderr = fly.finish()
    assert answered and answered[0].result == mav.MAV_RESULT_ACCEPTED, "the signed peer is answered"
    assert refused_while_flying > 3
    assert status == 0, stderr[-2000:]
    assert summary["mission_complete"] is True and summary["lanes_flown"] == summary["lanes"] == 1
    changes = vehicle_changes(fly.out / "vehicle.tlog")
    # AUTO, armed, to the mission's closing RTL: never LOITER, never disarmed, the mission never cleared
    assert changes.modes == [(10, False), (10, True), (11, True)], changes.modes
    assert changes.mission_changes == 0 and changes.param_values == 0
    assert "signing=on" in (fly.out / "autopilot.log").read_text()


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["fly", "--signing-key", "{missing}"], "--signing-key"),
        (["fly", "--link", "bogus:1"], "--link"),
        (["campaign", "--runs", "1", "--signing-key", "{key}"], "--signing-key"),
    ],
)
def test_bad_signing_and_link_options_exit_2_with_one_line(tmp_path, argv, names):
    key = tmp_path / "key.txt"
    key.write_text(PASSPHRASE)
    args = [a.format(missing=tmp_path / "nope.txt", key=key) for a in argv]
    run = run_cli(*args)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and "Traceback" not in run.stderr, run.stderr
