"""Links that hold: MAVLink 2 signing as the specification means it, and a udpout link nobody can take
over. Real `cropwing autopilot` processes, real pymavlink peers on loopback sockets."""

from __future__ import annotations

import hashlib
import socket
import time

from pymavlink import mavutil

from mavwire.dialect import mav
from tests.autopilot.ap_helpers import free_port, gcs_connection, wait_msg

PASSPHRASE = "cropwing trust passphrase"
SECRET = hashlib.sha256(PASSPHRASE.encode()).digest()


def _key_file(tmp_path):
    path = tmp_path / "key.txt"
    path.write_text(PASSPHRASE + "\n")
    return path


def _udpout_peer(port: int, secret: bytes | None = None):
    """A pymavlink peer that sends to the autopilot's listening ``port`` from its own socket."""
    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=255, source_component=190, dialect="ardupilotmega"
    )
    if secret is not None:
        conn.setup_signing(secret, sign_outgoing=True)
    return conn


def _request_message(codec) -> bytes:
    """A COMMAND_LONG asking for AUTOPILOT_VERSION, packed (and signed, if the codec signs) by ``codec``."""
    msg = codec.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    return bytes(msg.pack(codec))


def _acks(conn, timeout: float) -> list:
    out, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.1)
        if m is not None:
            out.append(m)
    return out


def test_a_replayed_signed_command_is_refused_from_any_socket(autopilot, tmp_path):
    port = free_port()
    ap, _ = autopilot("--gcs", f"udpin:127.0.0.1:{port}", "--signing-key", str(_key_file(tmp_path)))
    real = _udpout_peer(port, SECRET)
    real.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    captured = _request_message(real.mav)
    real.write(captured)
    assert [a.result for a in _acks(real, 2.0)][:1] == [mav.MAV_RESULT_ACCEPTED]

    real.write(captured)  # the same frame again, same socket
    thief = _udpout_peer(port)  # another socket, no key: it can only resend what it captured
    thief.write(captured)
    assert _acks(real, 1.5) == [] and _acks(thief, 1.5) == []
    time.sleep(0.5)
    thief.write(captured)  # later still
    assert _acks(thief, 1.5) == []

    real.write(_request_message(real.mav))  # a fresh signed frame is still accepted
    assert [a.result for a in _acks(real, 2.0)][:1] == [mav.MAV_RESULT_ACCEPTED]


def test_a_forged_frame_with_a_future_timestamp_cannot_block_the_real_stream(autopilot, tmp_path):
    port = free_port()
    ap, _ = autopilot("--gcs", f"udpin:127.0.0.1:{port}", "--signing-key", str(_key_file(tmp_path)))
    forger = _udpout_peer(port, b"\x01" * 32)  # same system/component/link id, wrong key
    forger.mav.signing.timestamp += 10**12  # far in the future
    forger.write(_request_message(forger.mav))
    assert _acks(forger, 1.0) == []
    real = _udpout_peer(port, SECRET)
    real.write(_request_message(real.mav))
    assert [a.result for a in _acks(real, 2.0)][:1] == [mav.MAV_RESULT_ACCEPTED]


def test_an_unsigned_command_changes_nothing_with_a_key(autopilot, tmp_path):
    port = free_port()
    ap, _ = autopilot("--gcs", f"udpin:127.0.0.1:{port}", "--signing-key", str(_key_file(tmp_path)))
    plain = _udpout_peer(port)
    plain.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 11, 0, 0, 0, 0, 0)  # RTL
    assert _acks(plain, 1.5) == []
    assert plain.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0) is None  # not even a peer
    signed = _udpout_peer(port, SECRET)
    signed.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    hb = wait_msg(signed, "HEARTBEAT", 3)
    assert hb is not None and hb.custom_mode == 0  # still MANUAL: the unsigned RTL did nothing


def test_a_foreign_heartbeat_cannot_redirect_udpout_telemetry(autopilot):
    ap, port = autopilot()  # pushes to 127.0.0.1:port, where the real ground station listens
    gcs = gcs_connection(port)
    vehicle_addr = next(iter(gcs.clients))  # where the heartbeats come from: the autopilot's udpout socket
    intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    intruder.bind(("127.0.0.1", 0))
    intruder.settimeout(0.2)
    codec = mav.MAVLink(None, srcSystem=254, srcComponent=190)
    heartbeat = bytes(
        codec.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(codec)
    )
    for _ in range(5):
        intruder.sendto(heartbeat, vehicle_addr)
        time.sleep(0.1)
    stolen, deadline = 0, time.monotonic() + 2.0
    while time.monotonic() < deadline:
        try:
            intruder.recvfrom(65535)
            stolen += 1
        except TimeoutError:
            pass
    intruder.close()
    assert stolen == 0
    assert wait_msg(gcs, "HEARTBEAT", 3) is not None  # the real ground station still hears it
