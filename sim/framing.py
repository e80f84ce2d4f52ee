"""A resynchronising MAVLink frame scanner for a link that may carry garbage.

pymavlink's stream parser trusts a start byte: a false 0xFD in noise makes it take the next len+12
bytes as one frame, and a real frame inside them is lost (the MAVLink C parser does the same). Here a
frame is accepted only if its CRC (with the message's CRC_EXTRA) checks; otherwise the scanner steps
one byte past the false start and looks again, so real frames hidden in a false one are still found.
Unknown message ids cannot be CRC-checked and count as garbage.
"""

from __future__ import annotations

from sim.mavframe import Frame, check_frame, frame_length

_MAX_BUFFER = 1 << 16


class FrameScanner:
    """Feed bytes, get CRC-checked :class:`Frame` s; ``garbage`` counts rejected starts and skipped runs."""

    def __init__(self):
        self._buf = bytearray()
        self.garbage = 0

    def feed(self, data: bytes) -> list[Frame]:
        return [frame for frame, _raw in self.feed_raw(data)]

    def feed_raw(self, data: bytes) -> list[tuple[Frame, bytes]]:
        """Like :meth:`feed`, each frame with its bytes as received (a signature check needs them)."""
        buf = self._buf
        buf += data
        if len(buf) > _MAX_BUFFER:  # a client flooding noise: keep only the tail
            del buf[:-_MAX_BUFFER]
            self.garbage += 1
        out = []
        while buf:
            start = _first_start(buf)
            if start < 0:
                self.garbage += 1
                buf.clear()
                break
            if start:
                self.garbage += 1
                del buf[:start]
            need = frame_length(buf)
            if need is None or len(buf) < need:
                break  # wait for the rest of the frame
            raw = bytes(buf[:need])
            frame = check_frame(raw)
            if frame is None:
                self.garbage += 1
                del buf[:1]
                continue
            out.append((frame, raw))
            del buf[:need]
        return out

    @property
    def buffered(self) -> int:
        """Bytes held back waiting for the rest of a (possibly false) frame."""
        return len(self._buf)

    def skip_stalled(self) -> list[Frame]:
        """Give up on a partial frame that has waited too long (a false start claiming a long payload):
        step past its start byte and rescan what is buffered."""
        return [frame for frame, _raw in self.skip_stalled_raw()]

    def skip_stalled_raw(self) -> list[tuple[Frame, bytes]]:
        if not self._buf:
            return []
        self.garbage += 1
        del self._buf[:1]
        return self.feed_raw(b"")


def _first_start(buf: bytearray) -> int:
    a, b = buf.find(0xFD), buf.find(0xFE)
    if a < 0:
        return b
    if b < 0:
        return a
    return min(a, b)
