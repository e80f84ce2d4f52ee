"""MAVLink 2 framing of the HIL hot path against pymavlink, and the resynchronising scanner."""

from __future__ import annotations

import random

from pymavlink.dialects.v20 import common as mavlink

from sim import mavframe as mf
from sim.framing import FrameScanner


def test_encoder_bytes_equal_pymavlink():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=51)
    enc = mf.Encoder(1, 51)
    values = (
        123456789,
        0.1,
        -0.2,
        -9.8,
        0.01,
        0.02,
        -0.03,
        0.2,
        0.01,
        0.4,
        985.5,
        1.1,
        229.0,
        13.5,
        0x1FFF,
        0,
    )
    for k in range(3):  # pymavlink advances its sequence number in send(), not pack()
        ours = enc.frame(mf.MSG_HIL_SENSOR, mf.HIL_SENSOR.pack(*values))
        mav.seq = k
        assert ours == mav.hil_sensor_encode(*values).pack(mav)
    gps = (5_000_000, 453721585, 82915845, 230_000, 100, 200, 1350, 1350, -3, 2, 18000, 3, 12, 0, 0)
    ours = enc.frame(mf.MSG_HIL_GPS, mf.HIL_GPS.pack(*gps))
    mav.seq = 3
    theirs = mav.hil_gps_encode(gps[0], gps[11], *gps[1:11], gps[12], gps[13], gps[14]).pack(mav)
    assert ours == theirs
    q = (
        50_000,
        0.99,
        0.01,
        0.04,
        0.0,
        0.1,
        0.2,
        0.3,
        453721585,
        82915845,
        230_000,
        1350,
        1,
        -2,
        1320,
        1350,
        80,
        -3,
        -995,
    )
    ours = enc.frame(mf.MSG_HIL_STATE_QUATERNION, mf.HIL_STATE_QUATERNION.pack(*q))
    mav.seq = 4
    assert ours == mav.hil_state_quaternion_encode(q[0], list(q[1:5]), *q[5:]).pack(mav)


def test_check_frame_decodes_actuators_and_rejects_bad_crc():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    controls = [0.5, -0.5, 0.0, 0.75] + [0.0] * 12  # trailing zeros are dropped on the wire
    frame = mav.hil_actuator_controls_encode(250_000, controls, 129, 1).pack(mav)
    got = mf.check_frame(frame)
    assert got.msgid == 93 and got.sysid == 1 and got.compid == 1
    time_usec, flags, *rest = mf.HIL_ACTUATOR_CONTROLS.unpack(got.payload)
    assert (time_usec, flags, rest[:4], rest[16]) == (250_000, 1, [0.5, -0.5, 0.0, 0.75], 129)
    broken = bytearray(frame)
    broken[12] ^= 0x40
    assert mf.check_frame(bytes(broken)) is None


def test_scanner_finds_frames_hidden_inside_false_starts():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mav.heartbeat_encode(6, 8, 0, 0, 0).pack(mav)
    rng = random.Random(5)
    scanner = FrameScanner()
    found = 0
    for _ in range(200):
        noise = bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 60)))
        # a false start claiming 255 bytes and a signature, then noise, then a real frame
        found += len(scanner.feed(b"\xfd\xff\x01" + noise + hb))
        while scanner.buffered:  # what the link's quiet-timeout does
            found += len(scanner.skip_stalled())
    # every heartbeat is recovered, none invented (pymavlink's stream parser loses most of them here)
    assert found == 200
    assert scanner.garbage > 200
