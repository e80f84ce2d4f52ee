"""MAVLink 2 message signing for the GCS links (optional, ``--signing-key FILE``).

The key file holds either the 32-byte secret as 64 hex digits, or a passphrase, which becomes the
key by SHA-256 (the convention of MAVProxy's ``signing setup``). With a key, every outgoing frame
is signed and unsigned or wrongly signed incoming frames are dropped.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

SIGNING_EPOCH_UNIX_S = 1420070400  # 2015-01-01, the origin of MAVLink signing timestamps


@dataclass(frozen=True, slots=True)
class SigningKey:
    secret: bytes
    initial_timestamp: int  # 10 us units since 2015-01-01; must only increase across restarts


def load_key(path: Path, unix_now_s: float) -> SigningKey:
    """Read a key file; raises ValueError naming the file if it holds no usable key."""
    try:
        text = Path(path).read_text().strip()
    except OSError as exc:
        raise ValueError(f"signing key {path}: unreadable ({exc.strerror})") from None
    if not text:
        raise ValueError(f"signing key {path}: empty file")
    try:
        secret = bytes.fromhex(text) if len(text) == 64 else b""
    except ValueError:
        secret = b""
    if len(secret) != 32:
        secret = hashlib.sha256(text.encode()).digest()
    return SigningKey(secret, int((unix_now_s - SIGNING_EPOCH_UNIX_S) * 1e5))


def apply(codec, key: SigningKey | None, link_id: int) -> None:
    """Make a pymavlink codec sign what it packs and verify what it parses."""
    if key is None:
        return
    codec.signing.secret_key = key.secret
    codec.signing.link_id = link_id & 0xFF
    codec.signing.timestamp = key.initial_timestamp
    codec.signing.sign_outgoing = True
