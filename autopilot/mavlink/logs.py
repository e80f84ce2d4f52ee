"""The onboard-log protocol (LOG_REQUEST_LIST / LOG_REQUEST_DATA / LOG_REQUEST_END): messages in,
messages out, no sockets and no clock.

A listing answers at once: one LOG_ENTRY per log, or the single ``LOG_ENTRY{id 0, num_logs 0}``
that says there are none, so no client waits on a timeout. Ids are 1..N under the ArduPilot identity
and 0..N-1 under PX4, as each stack numbers them. A data request is answered by LOG_DATA packets of
:data:`PACKET` bytes at rising offsets, :data:`BATCH` per :meth:`LogProtocol.poll` (the shell polls
every few milliseconds, so a whole-file request - MAVProxy asks for 0xFFFFFFFF bytes - streams
instead of flooding the link); a packet shorter than :data:`PACKET` (count 0 when the file ends on a
full packet) ends a request that reached the end of the log. Sizes are those of the listing, so
the bytes a client counts match LOG_ENTRY.size exactly. One transfer at a time: a new request
replaces the one under way.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.onboard_logs import LogEntry, OnboardLogs
from mavwire.dialect import mav

PACKET = 90  # LOG_DATA.data
BATCH = 16


@dataclass
class _Transfer:
    partner: object
    log_id: int
    file: object
    offset: int
    end: int


class LogProtocol:
    """The protocol over ``logs``; ``first_id`` is the id of the first log (1 ArduPilot, 0 PX4)."""

    def __init__(self, logs: OnboardLogs, first_id: int) -> None:
        self.logs = logs
        self.first_id = first_id
        self._listed: list[LogEntry] | None = None
        self._transfer: _Transfer | None = None

    def handle(self, msg, partner) -> list[tuple[object, object]]:
        """(partner, message) replies to one LOG_* message."""
        kind = msg.get_type()
        if kind == "LOG_REQUEST_LIST":
            return [(partner, m) for m in self._list(msg.start, msg.end)]
        if kind == "LOG_REQUEST_DATA":
            return self._start(partner, msg.id, msg.ofs, msg.count) + self.poll()
        if kind == "LOG_REQUEST_END":
            self._transfer = None
        return []

    def _list(self, start: int, end: int) -> list:
        self._listed = self.logs.entries()
        n = len(self._listed)
        if n == 0:
            return [mav.MAVLink_log_entry_message(0, 0, 0, 0, 0)]
        last_id = self.first_id + n - 1
        out = []
        for log_id in range(max(start, self.first_id), min(end, last_id) + 1):
            entry = self._listed[log_id - self.first_id]
            out.append(mav.MAVLink_log_entry_message(log_id, n, last_id, entry.time_utc_s, entry.size))
        return out

    def _start(self, partner, log_id: int, offset: int, count: int) -> list:
        """Begin a transfer; for a log that does not exist, the one empty packet that ends it."""
        listed = self._listed if self._listed is not None else self.logs.entries()
        index = log_id - self.first_id
        opened = self.logs.open(index, listed[index].size) if 0 <= index < len(listed) else None
        if opened is None:
            self._transfer = None
            return [(partner, _packet(log_id, offset, b""))]
        end = min(opened.size, offset + count)
        self._transfer = _Transfer(partner, log_id, opened, min(offset, end), end)
        return []

    def poll(self) -> list[tuple[object, object]]:
        """The next LOG_DATA packets of the transfer under way."""
        t = self._transfer
        if t is None:
            return []
        out = []
        while len(out) < BATCH and t.offset < t.end:
            data = t.file.read(t.offset, min(PACKET, t.end - t.offset))
            if not data:
                break
            out.append((t.partner, _packet(t.log_id, t.offset, data)))
            t.offset += len(data)
        if t.offset >= t.end or not out:
            self._transfer = None
            last_full = not out or len(data) == PACKET
            if t.end == t.file.size and last_full:
                out.append((t.partner, _packet(t.log_id, t.end, b"")))
        return out


def _packet(log_id: int, offset: int, data: bytes):
    return mav.MAVLink_log_data_message(log_id, offset, len(data), list(data.ljust(PACKET, b"\0")))
