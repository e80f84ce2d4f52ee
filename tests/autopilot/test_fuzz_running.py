"""A bounded end-to-end fuzz of the running processes: a real ``cropwing sim`` and ``cropwing autopilot``,
a few thousand fuzzed datagrams into the autopilot's GCS port (noise, truncated and corrupted frames,
valid frames with any field values, many of them addressed to the vehicle), while a pymavlink ground
station watches. Both processes stay alive and the vehicle still answers a command afterwards."""

from __future__ import annotations

import random
import re
import socket
import struct
import time

import pytest
from pymavlink import mavutil

from mavwire.dialect import mav
from tests.autopilot.ap_helpers import wait_msg
from tests.fuzz_frames import MESSAGE_IDS, frame
from tests.gcs.sitl import sitl

DATAGRAMS = 3000
SEED = 13
#: the messages the vehicle acts on: fuzzed more often, addressed to it
HANDLED = [
    mav.MAVLINK_MSG_ID_HEARTBEAT,
    mav.MAVLINK_MSG_ID_COMMAND_LONG,
    mav.MAVLINK_MSG_ID_COMMAND_INT,
    mav.MAVLINK_MSG_ID_SET_MODE,
    mav.MAVLINK_MSG_ID_PARAM_SET,
    mav.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
    mav.MAVLINK_MSG_ID_PARAM_REQUEST_LIST,
    mav.MAVLINK_MSG_ID_MISSION_COUNT,
    mav.MAVLINK_MSG_ID_MISSION_ITEM_INT,
    mav.MAVLINK_MSG_ID_MISSION_REQUEST_LIST,
    mav.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
    mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL,
    mav.MAVLINK_MSG_ID_MISSION_SET_CURRENT,
    mav.MAVLINK_MSG_ID_MISSION_ACK,
    mav.MAVLINK_MSG_ID_REQUEST_DATA_STREAM,
]
#: commands that end the process or power it down on purpose: not a fuzz finding
SHUTDOWN_COMMANDS = {mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN}
LOITER = 12  # ArduPlane custom mode number


def _offsets(cls) -> dict[str, int]:
    """Byte offset of each field in the wire payload (fields in wire order, arrays as one)."""
    out, pos = {}, 0
    tokens = re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format.lstrip("<"))
    for name, (count, code) in zip(cls.ordered_fieldnames, tokens, strict=False):
        out[name] = pos
        pos += struct.calcsize("<" + code) * int(count or 1)
    return out


def _fuzzed(rng: random.Random, seq: int) -> bytes:
    kind = rng.random()
    if kind < 0.15:
        return rng.randbytes(rng.randint(0, 300))
    msgid = rng.choice(HANDLED) if rng.random() < 0.6 else rng.choice(MESSAGE_IDS)
    cls = mav.mavlink_map[msgid]
    payload = bytearray(rng.randbytes(cls.unpacker.size))
    offsets = _offsets(cls)
    if rng.random() < 0.8:  # address most of them to the vehicle, so its handlers see them
        for name in ("target_system", "target_component"):
            if name in offsets:
                payload[offsets[name]] = 1
    if "command" in offsets:
        command = struct.unpack_from("<H", payload, offsets["command"])[0]
        if command in SHUTDOWN_COMMANDS:
            struct.pack_into("<H", payload, offsets["command"], mav.MAV_CMD_REQUEST_MESSAGE)
    data = frame(
        msgid, bytes(payload), seq=seq, sysid=rng.choice([255, 254, 1, 0]), compid=rng.randint(0, 255)
    )
    if kind < 0.3:
        return data[: rng.randint(1, len(data) - 1)]
    if kind < 0.4:
        corrupt = bytearray(data)
        corrupt[rng.randrange(len(corrupt))] ^= 1 << rng.randrange(8)
        return bytes(corrupt)
    return data


def _boot_ms_after(gcs, boot_ms: int, timeout: float) -> int | None:
    """The vehicle's time_boot_ms once it is past ``boot_ms`` (a GCS heartbeat each second meanwhile)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        m = wait_msg(gcs, "GLOBAL_POSITION_INT", timeout=1.0, cond=lambda m: m.time_boot_ms > boot_ms)
        if m is not None:
            return m.time_boot_ms
    return None


def _drain(sock: socket.socket) -> int:
    """How many datagrams wait on ``sock``."""
    sock.setblocking(False)
    count = 0
    while True:
        try:
            sock.recv(65535)
        except BlockingIOError:
            return count
        count += 1


def _command(gcs, command: int, *params: float) -> int | None:
    """Send a COMMAND_LONG to the vehicle; its COMMAND_ACK result (None if none came)."""
    gcs.mav.command_long_send(1, 1, command, 0, *params, *[0] * (7 - len(params)))
    ack = wait_msg(gcs, "COMMAND_ACK", timeout=5.0, cond=lambda m: m.command == command)
    return None if ack is None else ack.result


def _arm(gcs, timeout: float) -> int | None:
    """Arm once the pre-arm checks pass (home is set at the plant's first tick); the last result."""
    deadline = time.monotonic() + timeout
    result = None
    while time.monotonic() < deadline:
        result = _command(gcs, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if result == mav.MAV_RESULT_ACCEPTED:
            break
        time.sleep(0.5)
    return result


def _autopilot_version(gcs) -> object:
    gcs.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    return wait_msg(gcs, "AUTOPILOT_VERSION", timeout=5.0)


@pytest.mark.slow
def test_thousands_of_fuzzed_datagrams_leave_both_processes_alive_and_answering(tmp_path):
    # the PID controller: this is about the links, and it needs no solver warm-up before the first tick
    with sitl(tmp_path, "--controller", "pid") as (gcs_port, _api_port, children):
        gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190, dialect="ardupilotmega"
        )
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert gcs.wait_heartbeat(timeout=30) is not None
        assert _autopilot_version(gcs) is not None

        rng = random.Random(SEED)
        fuzzer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            for seq in range(DATAGRAMS):
                fuzzer.sendto(_fuzzed(rng, seq), ("127.0.0.1", gcs_port))
                if seq % 100 == 99:
                    time.sleep(0.02)  # let the vehicle's loop drain its socket (a flood is not the point)
                    gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                    children.check_alive()
            time.sleep(0.5)
            children.check_alive()
            # the vehicle parsed the fuzz and answered some of it (a udpin link replies to its sender)
            replies = _drain(fuzzer)
        finally:
            fuzzer.close()
        assert replies > 0

        # the vehicle still hears and answers the real ground station
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert wait_msg(gcs, "HEARTBEAT", timeout=5.0, cond=lambda m: m.get_srcSystem() == 1) is not None
        assert _autopilot_version(gcs) is not None, "no AUTOPILOT_VERSION after the fuzz"
        assert _command(gcs, mav.MAV_CMD_REQUEST_MESSAGE, 148) == mav.MAV_RESULT_ACCEPTED
        # and flies: in LOITER, armed, the plant link steps and the simulated time moves on (disarmed
        # the plant is held)
        assert _command(gcs, mav.MAV_CMD_DO_SET_MODE, 1, LOITER) == mav.MAV_RESULT_ACCEPTED
        assert _arm(gcs, timeout=60.0) == mav.MAV_RESULT_ACCEPTED
        t0 = _boot_ms_after(gcs, 0, timeout=60.0)
        assert t0 is not None and _boot_ms_after(gcs, t0, timeout=10.0) is not None
        children.check_alive()
        gcs.close()
