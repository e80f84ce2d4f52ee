"""MAVLink 2 signing: key files, read the same way by the vehicle, the sim and every ground tool, and
the check of incoming signed frames (:class:`LinkSigning`), shared by the autopilot's links and the
sim's plant link.

The file holds the 32-byte secret as 64 hex digits, or a passphrase, which becomes the key by SHA-256
(the convention of MAVProxy's ``signing setup``).

With a key, one :class:`LinkSigning` per link checks every incoming frame as the MAVLink 2 signing
specification asks:
- the signature (SHA-256 of key + frame, first 6 bytes) must match, checked before anything else, so a
  forged frame cannot move any state;
- timestamps are kept per stream (link id, system id, component id) and shared by every peer of the
  link: a frame whose timestamp is not newer than its stream's last is a replay, from whichever socket
  it comes;
- a stream not seen before is accepted only if its timestamp is at most one minute behind ours;
- our own timestamp (10 us units since 2015-01-01) follows the wall clock and never goes back.
Unsigned frames and frames failing a check are dropped and counted by reason.
"""

from __future__ import annotations

import hashlib
import hmac
from dataclasses import dataclass, field
from pathlib import Path

SIGNING_EPOCH_UNIX_S = 1420070400  # 2015-01-01, the origin of MAVLink signing timestamps
TICKS_PER_S = 100_000  # signing timestamps count 10 us
NEW_STREAM_MAX_AGE = 60 * TICKS_PER_S  # the specification's one minute
SIGNATURE_LEN = 13  # link id (1), timestamp (6), signature (6)


def read_key_file(path: str | Path) -> bytes:
    """The 32-byte secret in ``path``; ValueError naming the file if it holds no usable key."""
    try:
        text = Path(path).read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else "not a text file"
        raise ValueError(f"signing key {path}: unreadable ({reason})") from None
    if not text:
        raise ValueError(f"signing key {path}: empty file")
    try:
        secret = bytes.fromhex(text) if len(text) == 64 else b""
    except ValueError:
        secret = b""
    return secret if len(secret) == 32 else hashlib.sha256(text.encode()).digest()


@dataclass(frozen=True, slots=True)
class SigningKey:
    secret: bytes
    initial_timestamp: int  # 10 us units since 2015-01-01 at load time


def load_key(path: Path, unix_now_s: float) -> SigningKey:
    """Read a key file (:func:`read_key_file`); ValueError naming the file if it holds
    no usable key."""
    return SigningKey(read_key_file(path), timestamp_at(unix_now_s))


def timestamp_at(unix_s: float) -> int:
    """The signing timestamp (10 us units since 2015-01-01) of unix time ``unix_s``."""
    return int((unix_s - SIGNING_EPOCH_UNIX_S) * TICKS_PER_S)


@dataclass
class SigningCounts:
    """Frames accepted, and dropped by reason."""

    accepted: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    replayed: int = 0
    stale_stream: int = 0

    @property
    def dropped(self) -> int:
        return self.unsigned + self.bad_signature + self.replayed + self.stale_stream


@dataclass
class LinkSigning:
    """The signing state of one link, shared by its encoder and every peer's parser.

    ``timestamp`` is the next timestamp we sign with; :meth:`advance` moves it with the wall clock
    (``key.initial_timestamp`` at wall time 0).
    """

    key: SigningKey
    link_id: int
    timestamp: int = 0
    streams: dict[tuple[int, int, int], int] = field(default_factory=dict)
    counts: SigningCounts = field(default_factory=SigningCounts)

    def __post_init__(self) -> None:
        self.timestamp = max(self.timestamp, self.key.initial_timestamp)

    def advance(self, wall_s: float) -> None:
        self.timestamp = max(self.timestamp, self.key.initial_timestamp + int(wall_s * TICKS_PER_S))

    def accept(self, frame: bytes, src_system: int, src_component: int) -> bool:
        """Check one MAVLink 2 frame (header to signature); count it; True if it may be used."""
        signed = frame[:1] == b"\xfd" and len(frame) >= SIGNATURE_LEN + 12 and frame[2] & 0x01
        if not signed:  # MAVLink 1, or MAVLink 2 without incompat flag bit 0 (signed)
            self.counts.unsigned += 1
            return False
        expected = hashlib.sha256(self.key.secret + frame[:-6]).digest()[:6]
        if not hmac.compare_digest(expected, frame[-6:]):
            self.counts.bad_signature += 1
            return False
        link_id = frame[-SIGNATURE_LEN]
        stamp = int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, src_system, src_component)
        last = self.streams.get(stream)
        if last is not None and stamp <= last:
            self.counts.replayed += 1
            return False
        if last is None and stamp + NEW_STREAM_MAX_AGE < self.timestamp:
            self.counts.stale_stream += 1
            return False
        self.streams[stream] = stamp
        self.timestamp = max(self.timestamp, stamp)
        self.counts.accepted += 1
        return True
