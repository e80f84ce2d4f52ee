"""The onboard logs ground stations may download: the autopilot's own tlogs, read from disk.

The thin I/O part of the log and file services (autopilot/mavlink/logs.py, autopilot/mavlink/ftp.py):
a log's size is taken when it is listed or opened, and reads never go past it, so a tlog still being
written is served as the exact, stable prefix the listing announced.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

READ_BLOCK = 1 << 16  # bytes read from disk at once (requests come 90 or 239 bytes at a time)


@dataclass(frozen=True, slots=True)
class LogEntry:
    """One log: its file name, size in bytes and last change (Unix s, 0 unknown)."""

    name: str
    size: int
    time_utc_s: int


class DiskFile:
    """The first ``size`` bytes of ``path`` (an ``OpenFile`` of autopilot/mavlink/ftp.py)."""

    def __init__(self, path: Path, size: int) -> None:
        self.path = path
        self.size = size
        self._block_start = 0
        self._block = b""

    def read(self, offset: int, count: int) -> bytes:
        count = max(0, min(count, self.size - offset))
        if count == 0:
            return b""
        end = offset + count
        if not (self._block_start <= offset and end <= self._block_start + len(self._block)):
            try:
                with open(self.path, "rb") as f:
                    f.seek(offset)
                    self._block = f.read(min(max(READ_BLOCK, count), self.size - offset))
            except OSError:
                self._block = b""
            self._block_start = offset
        start = offset - self._block_start
        return self._block[start : start + count]


class OnboardLogs:
    """The logs at ``paths`` that exist now, in the order given."""

    def __init__(self, paths=()) -> None:
        self._paths = [Path(p) for p in paths]

    def add(self, path) -> None:
        self._paths.append(Path(path))

    def _present(self) -> list[tuple[Path, os.stat_result]]:
        out = []
        for path in self._paths:
            try:
                out.append((path, path.stat()))
            except OSError:
                continue  # not written yet, or gone
        return out

    def entries(self) -> list[LogEntry]:
        return [LogEntry(p.name, st.st_size, int(st.st_mtime)) for p, st in self._present()]

    def open(self, index: int, size: int | None = None) -> DiskFile | None:
        """Log ``index`` (0-based, in :meth:`entries` order), its first ``size`` bytes (None: as now)."""
        present = self._present()
        if not 0 <= index < len(present):
            return None
        path, st = present[index]
        return DiskFile(path, st.st_size if size is None else min(size, st.st_size))
