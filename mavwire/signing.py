"""MAVLink 2 signing key files, read the same way by the vehicle and by every ground tool.

The file holds the 32-byte secret as 64 hex digits, or a passphrase, which becomes the key by SHA-256
(the convention of MAVProxy's ``signing setup``).
"""

from __future__ import annotations

import hashlib
from pathlib import Path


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
