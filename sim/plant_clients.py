"""Which connection to the HIL port may step the plant (docs/hil-link.md, "One plant client").

Pure rules, no sockets and no clock reads (the caller passes wall times). Every connection gets a
:class:`PeerFilter`: its bytes are scanned for CRC-checked frames (:class:`sim.framing.FrameScanner`);
frames from another system id than the autopilot's, and with a signing key frames that fail the
MAVLink 2 signing check (:class:`mavwire.signing.LinkSigning`, one per server, so a frame replayed on
another connection is still a replay), are dropped and counted. A connection *qualifies* by the first
HEARTBEAT or HIL_ACTUATOR_CONTROLS that passed: only a qualified connection can become the plant client.
One that has sent :data:`GARBAGE_LIMIT_BYTES` or waited :data:`QUALIFY_TIMEOUT_S` without qualifying
is to be closed.
"""

from __future__ import annotations

from dataclasses import dataclass

from mavwire.signing import LinkSigning
from sim import mavframe as mf
from sim.framing import FrameScanner

#: the autopilot's system id on the plant link (docs/hil-link.md)
AUTOPILOT_SYSID = 1
#: the frames by which a connection shows it is an autopilot (the contract's autopilot -> sim frames)
QUALIFYING = (mf.MSG_HEARTBEAT, mf.MSG_HIL_ACTUATOR_CONTROLS)
#: bytes a connection may send before its first qualifying frame (a real autopilot needs one frame)
GARBAGE_LIMIT_BYTES = 4096
#: wall seconds a connection may stay open before its first qualifying frame (an autopilot sends a
#: HEARTBEAT at once on connecting, and one a second)
QUALIFY_TIMEOUT_S = 5.0


@dataclass
class PeerCounts:
    """Totals over every connection of a server: what was read and what was dropped."""

    peers: int = 0  # connections accepted
    bytes_read: int = 0
    frames_read: int = 0  # CRC-checked frames
    garbage: int = 0  # rejected frame starts and skipped runs (FrameScanner.garbage)
    foreign: int = 0  # valid frames from another system id, or not HIL frames before qualifying
    unsigned: int = 0  # with a key: unsigned, badly signed or replayed frames
    closed: int = 0  # connections closed for not qualifying in time

    @property
    def dropped(self) -> int:
        return self.foreign + self.unsigned


class PeerFilter:
    """One connection's view: bytes in, the frames that passed out. ``opened_s``: wall time (s) it
    was accepted. ``signing``: the server's check, None without a key. ``counts`` is shared."""

    def __init__(self, opened_s: float, counts: PeerCounts, signing: LinkSigning | None = None) -> None:
        self.opened_s = opened_s
        self.qualified = False
        self._counts = counts
        self._signing = signing
        self._scanner = FrameScanner()
        self._bytes = 0

    def feed(self, data: bytes) -> list[mf.Frame]:
        """Frames in ``data`` from the autopilot's system id (signed, with a key), in order."""
        self._bytes += len(data)
        self._counts.bytes_read += len(data)
        return self._pass(self._scanner.feed_raw(data))

    def skip_stalled(self) -> list[mf.Frame]:
        """Give up on a partial frame that has waited too long (see FrameScanner.skip_stalled)."""
        return self._pass(self._scanner.skip_stalled_raw())

    def hopeless(self, now_s: float) -> bool:
        """True if this connection should be closed: too many bytes or too long without qualifying."""
        if self.qualified:
            return False
        return self._bytes >= GARBAGE_LIMIT_BYTES or now_s - self.opened_s >= QUALIFY_TIMEOUT_S

    def _pass(self, scanned: list[tuple[mf.Frame, bytes]]) -> list[mf.Frame]:
        counts = self._counts
        counts.garbage += self._scanner.garbage
        self._scanner.garbage = 0
        counts.frames_read += len(scanned)
        out = []
        for frame, raw in scanned:
            if frame.sysid != AUTOPILOT_SYSID:
                counts.foreign += 1
                continue
            if self._signing is not None and not self._signing.accept(raw, frame.sysid, frame.compid):
                counts.unsigned += 1
                continue
            if frame.msgid in QUALIFYING:
                self.qualified = True
            if self.qualified:
                out.append(frame)
            else:
                counts.foreign += 1  # before qualifying, other messages are no sign of an autopilot
        return out
