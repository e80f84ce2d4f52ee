"""MAVLink framing over a transport: one parser per peer, one sequence counter per link.

Frames that fail to parse are counted and dropped (a malformed frame never stops the process). With a
signing key every frame is checked by the link's one :class:`~autopilot.link.signing.LinkSigning`
(shared by all peers, so a replay from another socket is still a replay) before anyone sees it, and a
peer becomes known to its transport only by a frame that passed.
"""

from __future__ import annotations

import struct

from autopilot.link.signing import LinkSigning, SigningKey
from autopilot.link.signing import apply as apply_signing
from mavwire.dialect import mav


def new_codec(src_system: int = 1, src_component: int = 1) -> mav.MAVLink:
    codec = mav.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    codec.robust_parsing = True
    return codec


class MavConn:
    """MAVLink over one transport (see :mod:`autopilot.link.transport`)."""

    def __init__(self, transport, name: str, signing: SigningKey | None = None, link_id: int = 0) -> None:
        self.transport = transport
        self.name = name
        self.signing = LinkSigning(signing, link_id) if signing is not None else None
        self._encoder = self._codec()
        self._parsers: dict[object, mav.MAVLink] = {}
        self.bad_frames = 0
        self.datagrams = getattr(transport, "datagrams", False)

    def _codec(self) -> mav.MAVLink:
        codec = new_codec()
        apply_signing(codec, self.signing)
        return codec

    def fileno(self) -> int:
        return self.transport.fileno()

    def recv(self, wall_s: float) -> list[tuple[object, object, bytes]]:
        """[(peer, message, raw bytes)] of every complete, valid (and, with a key, signed) frame now
        readable."""
        if self.signing is not None:
            self.signing.advance(wall_s)
        out = []
        for peer, data in self.transport.recv(wall_s):
            parser = self._parsers.get(peer)
            if parser is None:
                parser = self._parsers[peer] = self._codec()
            elif self.datagrams and parser.buf_len():
                # a datagram carries whole frames: a truncated one never continues in the next
                self.bad_frames += 1
                parser = self._parsers[peer] = self._codec()
            try:
                msgs = parser.parse_buffer(data) or []
            except (mav.MAVError, struct.error, ValueError, IndexError, TypeError):
                self.bad_frames += 1
                self._parsers[peer] = self._codec()
                continue
            for msg in msgs:
                if msg.get_type() == "BAD_DATA":
                    self.bad_frames += 1
                    continue
                raw = bytes(msg.get_msgbuf())
                if self.signing is not None and not self.signing.accept(
                    raw, msg.get_srcSystem(), msg.get_srcComponent()
                ):
                    continue
                self.transport.heard(peer, wall_s)
                out.append((peer, msg, raw))
        return out

    def encode(self, msg) -> bytes:
        if self.signing is None:
            return bytes(msg.pack(self._encoder))
        self._encoder.signing.timestamp = max(self._encoder.signing.timestamp, self.signing.timestamp)
        data = bytes(msg.pack(self._encoder))
        self.signing.timestamp = self._encoder.signing.timestamp  # pymavlink stepped it for this frame
        return data

    def send(self, peer, data: bytes) -> None:
        self.transport.send(peer, data)

    def broadcast(self, data: bytes, wall_s: float) -> None:
        self.transport.broadcast(data, wall_s)

    def close(self) -> None:
        self.transport.close()


class TlogFile:
    """The standard .tlog: each record an 8-byte big-endian microsecond timestamp, then the packet."""

    def __init__(self, path) -> None:
        self._f = open(path, "wb")  # noqa: SIM115 - held open for the process's life

    def write(self, time_us: int, packet: bytes) -> None:
        self._f.write(struct.pack(">Q", max(0, int(time_us))) + packet)

    def flush(self) -> None:
        self._f.flush()

    def close(self) -> None:
        self._f.close()
