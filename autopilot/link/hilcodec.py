"""A fast MAVLink 2 frame reader for the plant link's few message types.

The lockstep link carries three messages per board tick; pymavlink's general parser costs about as
much as the rest of the tick, so the plant link reads frames here: find STX, check the CRC (with
the dialect's CRC extra), unpack the payload with the dialect's own struct layout. Frames with a
bad CRC are counted and skipped byte by byte until the next STX (a malformed frame never stops the
link); MAVLink 1 frames and messages we do not know are counted and skipped whole.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mav

try:  # the C CRC pymavlink itself uses when available
    from fastcrc.crc16 import mcrf4xx as _crc
except ImportError:  # pragma: no cover - pure-Python fallback
    from pymavlink.generator.mavcrc import x25crc_slow

    def _crc(data: bytes, start: int = 0xFFFF) -> int:
        c = x25crc_slow()
        c.crc = start
        c.accumulate(data)
        return c.crc


STX2 = 0xFD
HEADER = 10
SIGNATURE = 13


class FrameReader:
    """Feed bytes, get (msgid, fields tuple in the dialect's wire order, raw frame) per valid frame
    of the message ids in ``wanted``; other valid frames are counted in ``skipped``."""

    def __init__(self, wanted: tuple[int, ...]) -> None:
        self._buf = bytearray()
        self._wanted = {i: mav.mavlink_map[i] for i in wanted}
        self.bad = 0
        self.skipped = 0

    def feed(self, data: bytes) -> list[tuple[int, tuple, bytes]]:
        buf = self._buf
        buf += data
        out = []
        pos = 0
        n = len(buf)
        while True:
            start = buf.find(STX2, pos)
            if start < 0:
                if pos < n:
                    self.bad += 1  # bytes that start no MAVLink 2 frame
                pos = n
                break
            if n - start < HEADER + 2:
                pos = start
                break
            length, incompat = buf[start + 1], buf[start + 2]
            end = start + HEADER + length + 2 + (SIGNATURE if incompat & 1 else 0)
            if end > n:
                pos = start
                break
            msgid = buf[start + 7] | (buf[start + 8] << 8) | (buf[start + 9] << 16)
            cls = mav.mavlink_map.get(msgid)
            if cls is None:
                self.skipped += 1  # unknown id: its CRC cannot be checked; skip to the next STX
                pos = start + 1
                continue
            crc_end = start + HEADER + length
            crc = _crc(bytes(buf[start + 1 : crc_end]) + bytes((cls.crc_extra,)))
            if crc != buf[crc_end] | (buf[crc_end + 1] << 8):
                self.bad += 1
                pos = start + 1
                continue
            pos = end
            wanted = self._wanted.get(msgid)
            if wanted is None:
                self.skipped += 1
                continue
            payload = bytes(buf[start + HEADER : crc_end])
            size = wanted.unpacker.size
            if len(payload) < size:  # MAVLink 2 trims trailing zero bytes
                payload += bytes(size - len(payload))
            out.append((msgid, wanted.unpacker.unpack(payload[:size]), bytes(buf[start:end])))
        del buf[:pos]
        if len(buf) > 4096:  # no STX in a long run of garbage: drop it
            self.bad += 1
            buf.clear()
        return out
