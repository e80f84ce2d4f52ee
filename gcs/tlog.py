"""Telemetry logs in the standard ``.tlog`` format: per packet an 8-byte big-endian timestamp
(microseconds since the Unix epoch) followed by the raw MAVLink packet.

That is what MAVProxy, QGroundControl and ``mavlogdump.py`` write and read; reading goes through
``mavutil.mavlink_connection(path)`` so a file this module cannot read, pymavlink cannot either.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from gcs.mavlink import mavutil

_STAMP = struct.Struct(">Q")


def encode_record(time_usec: int, packet: bytes) -> bytes:
    """One tlog record: the timestamp (µs since the epoch) then the packet bytes unchanged."""
    return _STAMP.pack(time_usec) + bytes(packet)


class TlogWriter:
    """Appends packets to a tlog; safe to call from the receive thread and the sender alike.

    The caller passes the timestamp (µs since the epoch) so this stays free of clock reads.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO | None = open(self.path, "wb")  # noqa: SIM115 (closed in close())
        self._lock = threading.Lock()
        self.records = 0

    def write(self, time_usec: int, packet: bytes) -> None:
        with self._lock:
            if self._file is None:
                return
            self._file.write(encode_record(time_usec, packet))
            self.records += 1

    def flush(self) -> None:
        with self._lock:
            if self._file is not None:
                self._file.flush()

    def close(self) -> None:
        with self._lock:
            if self._file is not None:
                self._file.close()
                self._file = None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_tlog(path: str | Path) -> Iterator:
    """Yield every MAVLink message of a tlog, in file order, with ``msg._timestamp`` (s since epoch).

    Messages of every system are yielded (the GCS's own requests too); ``BAD_DATA`` is skipped.
    Raises FileNotFoundError naming the path when it does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such tlog: {path}")
    conn = mavutil.mavlink_connection(str(path), robust_parsing=True)
    try:
        while True:
            msg = conn.recv_msg()
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                continue
            yield msg
    finally:
        conn.close()
