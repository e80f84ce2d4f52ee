"""MAVFTP (FILE_TRANSFER_PROTOCOL) server core: request payloads in, reply payloads out.

A read-only server: ListDirectory, OpenFileRO, ReadFile, BurstReadFile, CalcFileCRC32,
TerminateSession and ResetSessions; every other opcode gets NAK UnknownCommand at once, so no client
waits on a timeout. What it serves comes from a :class:`FileTree` (autopilot/mavlink/files.py); a file
is snapshotted at its open, so the length the open reports is exactly what the reads give.

Pure: no sockets, no clock. ``partner`` is any hashable naming the client (the vehicle passes
(link, address, sysid, compid)); sessions and the retransmit cache are kept per partner.
"""

from __future__ import annotations

import dataclasses
import struct
import zlib
from dataclasses import dataclass
from typing import Protocol

PAYLOAD_LEN = 251
HEADER = struct.Struct("<HBBBBBxI")  # seq, session, opcode, size, req_opcode, burst_complete, pad, offset
MAX_DATA = PAYLOAD_LEN - HEADER.size  # 239

# opcodes (MAVLink FTP)
NONE, TERMINATE_SESSION, RESET_SESSIONS, LIST_DIRECTORY, OPEN_FILE_RO, READ_FILE = 0, 1, 2, 3, 4, 5
CALC_FILE_CRC32, BURST_READ_FILE = 14, 15
ACK, NAK = 128, 129
# NAK error codes
FAIL, INVALID_SESSION, EOF, UNKNOWN_COMMAND, FILE_NOT_FOUND = 1, 4, 6, 7, 10

#: open files at once, over all clients (the oldest is closed to open one more)
MAX_SESSIONS = 4
#: ACKs one BurstReadFile request is answered with at most; the client asks on from where it ended
BURST_PACKETS = 64


@dataclass(frozen=True, slots=True)
class Entry:
    """A directory entry: a file with its size in bytes, or a directory (size None)."""

    name: str
    size: int | None = None


class OpenFile(Protocol):
    """A file snapshotted at its open: ``size`` bytes, ``read(offset, count)`` within them."""

    size: int

    def read(self, offset: int, count: int) -> bytes: ...


class FileTree(Protocol):
    """What the server shows. Paths are relative to the root, without leading or trailing '/'
    ("" is the root); ``query`` is what followed '?' in the request ("" if nothing)."""

    def list_dir(self, path: str) -> list[Entry] | None:
        """The entries of directory ``path``, None if there is no such directory."""

    def open(self, path: str, query: str) -> OpenFile | None:
        """A snapshot of file ``path``, None if there is no such file."""


class MemoryFile:
    """An :class:`OpenFile` over bytes held in memory."""

    def __init__(self, data: bytes) -> None:
        self._data = bytes(data)
        self.size = len(self._data)

    def read(self, offset: int, count: int) -> bytes:
        return self._data[offset : offset + count]


@dataclass(frozen=True, slots=True)
class Frame:
    """One FTP payload, decoded."""

    seq: int
    session: int
    opcode: int
    size: int
    req_opcode: int
    burst_complete: int
    offset: int
    data: bytes

    def pack(self) -> bytes:
        head = HEADER.pack(
            self.seq & 0xFFFF,
            self.session,
            self.opcode,
            self.size,
            self.req_opcode,
            self.burst_complete,
            self.offset,
        )
        return (head + self.data).ljust(PAYLOAD_LEN, b"\0")


def decode(payload) -> Frame | None:
    """The frame in a FILE_TRANSFER_PROTOCOL payload (list of ints or bytes), None if too short."""
    raw = bytes(payload)
    if len(raw) < HEADER.size:
        return None
    seq, session, opcode, size, req_opcode, burst, offset = HEADER.unpack_from(raw)
    data = raw[HEADER.size :]
    return Frame(seq, session, opcode, size, req_opcode, burst, offset, data[: min(size, len(data))])


def crc32(data: bytes) -> int:
    """ArduPilot's FTP CRC: reflected CRC-32 seeded 0 with no final XOR."""
    return zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF


def split_path(raw: bytes) -> tuple[str, str]:
    """(path, query) of a request's path bytes: NUL-terminated, '/'-separated, optional '?query'."""
    text = raw.split(b"\0", 1)[0].decode("utf-8", "replace")
    path, _, query = text.partition("?")
    parts = [p for p in path.split("/") if p and p != "."]
    return "/".join(parts), query


class FtpServer:
    """The server over ``tree``."""

    def __init__(self, tree: FileTree) -> None:
        self.tree = tree
        self._sessions: dict[tuple[object, int], OpenFile] = {}  # insertion order = age
        self._last: dict[object, tuple[tuple, list[bytes]]] = {}  # partner -> (request key, replies)

    def handle(self, partner, payload) -> list[bytes]:
        """The reply payloads (in order) to one request payload from ``partner``."""
        req = decode(payload)
        if req is None or req.opcode in (ACK, NAK):
            return []
        key = (req.seq, req.session, req.opcode, req.offset)
        cached = self._last.get(partner)
        if cached is not None and cached[0] == key:
            return cached[1]  # a retransmitted request: the same answer again
        replies = [r.pack() for r in self._answer(partner, req)]
        self._last[partner] = (key, replies)
        return replies

    # -- replies -------------------------------------------------------------------------------
    @staticmethod
    def _ack(req: Frame, data: bytes = b"", offset: int | None = None, seq: int | None = None) -> Frame:
        return Frame(
            (req.seq + 1) if seq is None else seq,
            req.session,
            ACK,
            len(data),
            req.opcode,
            0,
            req.offset if offset is None else offset,
            data,
        )

    @staticmethod
    def _nak(req: Frame, code: int, offset: int | None = None, seq: int | None = None) -> Frame:
        return Frame(
            (req.seq + 1) if seq is None else seq,
            req.session,
            NAK,
            1,
            req.opcode,
            0,
            req.offset if offset is None else offset,
            bytes([code]),
        )

    def _answer(self, partner, req: Frame) -> list[Frame]:
        op = req.opcode
        if op == NONE:
            return [self._ack(req)]
        if op == TERMINATE_SESSION:
            self._sessions.pop((partner, req.session), None)
            return [self._ack(req)]
        if op == RESET_SESSIONS:
            for key in [k for k in self._sessions if k[0] == partner]:
                del self._sessions[key]
            return [self._ack(req)]
        if op == LIST_DIRECTORY:
            return [self._list(req)]
        if op == OPEN_FILE_RO:
            return [self._open(partner, req)]
        if op == CALC_FILE_CRC32:
            path, query = split_path(req.data)
            opened = self.tree.open(path, query)
            if opened is None:
                return [self._nak(req, FILE_NOT_FOUND)]
            return [self._ack(req, struct.pack("<I", crc32(opened.read(0, opened.size))))]
        if op in (READ_FILE, BURST_READ_FILE):
            opened = self._sessions.get((partner, req.session))
            if opened is None:
                return [self._nak(req, INVALID_SESSION)]
            chunk = req.size if 0 < req.size <= MAX_DATA else MAX_DATA
            if op == READ_FILE:
                if req.offset >= opened.size:
                    return [self._nak(req, EOF)]
                data = opened.read(req.offset, chunk)
                return [self._ack(req, data) if data else self._nak(req, FAIL)]  # empty: unreadable
            return self._burst(req, opened, chunk)
        return [self._nak(req, UNKNOWN_COMMAND)]

    def _list(self, req: Frame) -> Frame:
        path, _ = split_path(req.data)
        entries = self.tree.list_dir(path)
        if entries is None:
            return self._nak(req, FILE_NOT_FOUND)
        if req.offset >= len(entries):
            return self._nak(req, EOF)
        out = b""
        for entry in entries[req.offset :]:
            text = f"D{entry.name}" if entry.size is None else f"F{entry.name}\t{entry.size}"
            item = text.encode("utf-8") + b"\0"
            if len(out) + len(item) > MAX_DATA:
                break
            out += item
        if not out:  # one name longer than a frame: nothing can carry it
            return self._nak(req, FAIL)
        return self._ack(req, out)

    def _open(self, partner, req: Frame) -> Frame:
        path, query = split_path(req.data)
        opened = self.tree.open(path, query)
        if opened is None:
            return self._nak(req, FILE_NOT_FOUND)
        key = (partner, req.session)
        self._sessions.pop(key, None)
        while len(self._sessions) >= MAX_SESSIONS:
            del self._sessions[next(iter(self._sessions))]
        self._sessions[key] = opened
        return self._ack(req, struct.pack("<I", opened.size), offset=0)

    def _burst(self, req: Frame, opened: OpenFile, chunk: int) -> list[Frame]:
        """ACKs at rising offset and seq; the one ending the burst has burst_complete; a short one
        (or a NAK EOF at the length) tells the client the file ended."""
        if req.offset >= opened.size:
            return [self._nak(req, EOF, offset=opened.size)]
        out, offset, seq = [], req.offset, req.seq + 1
        while offset < opened.size and len(out) < BURST_PACKETS:
            data = opened.read(offset, chunk)
            if not data:
                break  # unreadable (the file went away under its snapshot)
            out.append(self._ack(req, data, offset=offset, seq=seq))
            offset += len(data)
            seq += 1
        if not out:
            return [self._nak(req, FAIL)]
        out[-1] = dataclasses.replace(out[-1], burst_complete=1)
        if offset >= opened.size and out[-1].size == chunk:
            out.append(self._nak(req, EOF, offset=opened.size, seq=seq))
        return out
