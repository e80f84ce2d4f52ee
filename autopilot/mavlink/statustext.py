"""STATUSTEXT chunking, as MAVLink 2 defines it (pure).

A text of at most :data:`TEXT_LEN` characters is one message with id 0. A longer one gets one new
nonzero id and goes as chunks of :data:`TEXT_LEN` characters with chunk_seq 0, 1, ...; a chunk
shorter than :data:`TEXT_LEN` ends it, so a text of an exact multiple of that length ends with an
empty chunk. MAVProxy and MAVSDK join the chunks again; a MAVLink 1 reader sees each chunk alone.
"""

from __future__ import annotations

from mavwire.dialect import mav

TEXT_LEN = 50
MAX_CHUNKS = 256  # chunk_seq is a u8


class StatusTexts:
    """Builds the STATUSTEXT messages of one sender; ids for chunked texts run 1..65535 and wrap."""

    def __init__(self) -> None:
        self._last_id = 0

    def messages(self, text: str, severity: int) -> list:
        raw = text.encode("ascii", "replace")
        if len(raw) <= TEXT_LEN:
            return [mav.MAVLink_statustext_message(severity, raw, 0, 0)]
        raw = raw[: MAX_CHUNKS * TEXT_LEN - 1]  # the last chunk must be short
        self._last_id = self._last_id % 0xFFFF + 1
        chunks = [raw[i : i + TEXT_LEN] for i in range(0, len(raw), TEXT_LEN)]
        if len(chunks[-1]) == TEXT_LEN:
            chunks.append(b"")
        return [
            mav.MAVLink_statustext_message(severity, chunk, self._last_id, seq)
            for seq, chunk in enumerate(chunks)
        ]
