"""MAVLink 2 framing for the HIL hot path: encode the three tick messages, decode CRC-checked frames.

Written from the MAVLink 2 packet format (0xFD, len, incompat, compat, seq, sysid, compid, msgid[3],
payload with trailing zeros dropped, CRC-16/MCRF4XX over everything after the start byte plus the
message's CRC_EXTRA, optional 13-byte signature). pymavlink supplies only the per-message CRC_EXTRA
table. The CRC runs compiled; everything else is ``struct``: the tick costs a few microseconds instead of
pymavlink's generic pack/decode, and the bytes are the same as pymavlink's.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
from numba import njit
from pymavlink.dialects.v20 import common as mavlink

MSG_HEARTBEAT = 0
MSG_HIL_ACTUATOR_CONTROLS = 93
MSG_HIL_SENSOR = 107
MSG_HIL_GPS = 113
MSG_HIL_STATE_QUATERNION = 115

CRC_EXTRA = {msgid: cls.crc_extra for msgid, cls in mavlink.mavlink_map.items()}
FULL_LENGTH = {msgid: cls.unpacker.size for msgid, cls in mavlink.mavlink_map.items()}

# wire order (fields sorted by size, extensions last), as the MAVLink 2 specification lays them out
# HIL_SENSOR: time_usec, acc xyz, gyro xyz, mag xyz, abs, diff, pressure alt, temperature, fields, id
HIL_SENSOR = struct.Struct("<Q13fIB")
# HIL_GPS: time, lat, lon, alt, eph, epv, vel, vn, ve, vd, cog, fix, satellites, id, yaw
HIL_GPS = struct.Struct("<Q3i3H3hH3BH")
HIL_STATE_QUATERNION = struct.Struct("<Q4f3f3i3h2H3h")
HIL_ACTUATOR_CONTROLS = struct.Struct("<QQ16fB")  # time_usec, flags, controls[16], mode


@njit(cache=True)
def _crc(buf, start, end, extra):
    crc = 0xFFFF
    for i in range(start, end + 1):
        b = buf[i] if i < end else extra
        tmp = (b ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def crc16(data: bytes, extra: int) -> int:
    """CRC-16/MCRF4XX (MAVLink's X.25) of ``data`` followed by the byte ``extra``."""
    return int(_crc(np.frombuffer(data, dtype=np.uint8), 0, len(data), extra))


class Encoder:
    """Frames payloads as MAVLink 2 from one (sysid, compid), with its own sequence counter."""

    def __init__(self, sysid: int, compid: int):
        self.sysid, self.compid = sysid, compid
        self.seq = 0

    def frame(self, msgid: int, payload: bytes) -> bytes:
        body = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 drops trailing zeros, keeps one byte
        head = struct.pack(
            "<BBBBBBBHB",
            0xFD,
            len(body),
            0,
            0,
            self.seq,
            self.sysid,
            self.compid,
            msgid & 0xFFFF,
            msgid >> 16,
        )
        self.seq = (self.seq + 1) & 0xFF
        rest = head[1:] + body
        return head[:1] + rest + struct.pack("<H", crc16(rest, CRC_EXTRA[msgid]))


@dataclass(frozen=True, slots=True)
class Frame:
    """A CRC-checked frame: ids and the payload zero-padded back to the message's full length."""

    msgid: int
    sysid: int
    compid: int
    payload: bytes


def frame_length(buf: bytearray) -> int | None:
    """Total length of the frame starting at buf[0] (a start byte), or None if too few bytes to tell."""
    if len(buf) < 3:
        return None
    if buf[0] == 0xFD:
        return 12 + buf[1] + (13 if buf[2] & 0x01 else 0)
    return 8 + buf[1]


def check_frame(frame: bytes) -> Frame | None:
    """The frame if its CRC checks against a known message's CRC_EXTRA, else None."""
    if frame[0] == 0xFD:
        n = frame[1]
        msgid = frame[7] | frame[8] << 8 | frame[9] << 16
        sysid, compid, hdr = frame[5], frame[6], 10
    else:
        n = frame[1]
        msgid, sysid, compid, hdr = frame[5], frame[3], frame[4], 6
    extra = CRC_EXTRA.get(msgid)
    if extra is None:
        return None
    crc = int(_crc(np.frombuffer(frame, dtype=np.uint8), 1, hdr + n, extra))
    if crc != frame[hdr + n] | frame[hdr + n + 1] << 8:
        return None
    return Frame(msgid, sysid, compid, frame[hdr : hdr + n] + b"\0" * max(0, FULL_LENGTH[msgid] - n))
