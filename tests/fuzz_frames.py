"""Hypothesis strategies for MAVLink 2 bytes a hostile or broken link delivers: frames with a valid CRC
and any payload (so any field value: NaN, infinities, out-of-range enums, unterminated strings),
optionally signed with a key, truncated frames and random bytes."""

from __future__ import annotations

import hashlib
import struct

from hypothesis import strategies as st
from pymavlink.generator.mavcrc import x25crc

from mavwire.dialect import mav

MESSAGE_IDS = sorted(mav.mavlink_map)


def frame(msgid: int, payload: bytes, seq: int = 0, sysid: int = 255, compid: int = 190, crc_ok: bool = True,
          signature: tuple[bytes, int, int] | None = None) -> bytes:  # fmt: skip
    """A MAVLink 2 frame of ``msgid`` around ``payload`` with its CRC (its dialect CRC extra; flipped when
    not ``crc_ok``); ``signature`` = (secret, link id, timestamp) signs it as the specification says."""
    incompat = 1 if signature is not None else 0
    header = struct.pack(
        "<BBBBBBBHB", 0xFD, len(payload), incompat, 0, seq & 0xFF, sysid, compid, msgid & 0xFFFF, msgid >> 16
    )
    cls = mav.mavlink_map.get(msgid)
    crc = x25crc(header[1:] + payload)
    crc.accumulate(bytes([cls.crc_extra if cls is not None else 0]))
    value = crc.crc if crc_ok else crc.crc ^ 0x5A5A
    out = header + payload + struct.pack("<H", value)
    if signature is not None:
        secret, link_id, stamp = signature
        out += bytes([link_id]) + stamp.to_bytes(6, "little")
        out += hashlib.sha256(secret + out).digest()[:6]
    return out


@st.composite
def valid_frames(draw, msgids=MESSAGE_IDS) -> tuple[int, bytes]:
    """(msgid, payload) of a known message: random payload bytes of its wire length, or trimmed of
    trailing zeros as MAVLink 2 senders do (so every field holds any value its type can)."""
    msgid = draw(st.sampled_from(msgids))
    size = mav.mavlink_map[msgid].unpacker.size
    payload = draw(st.binary(min_size=size, max_size=size))
    if draw(st.booleans()):
        payload = payload.rstrip(b"\0") or b"\0"
    return msgid, payload


def truncated(data: bytes, cut: int) -> bytes:
    """``data`` without its last ``cut`` bytes (at least one byte dropped, at least one kept)."""
    cut = max(1, min(cut, len(data) - 1))
    return data[:-cut]
