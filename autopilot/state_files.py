"""The autopilot's state files (parameters, mission): written so a kill at any moment leaves either the
old file or the new one, read so that any garbage gives a reason, never an exception."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path: Path, text: str) -> None:
    """Replace ``path`` by ``text``: a temporary file beside it, flushed to disk, renamed over it, and
    the directory entry flushed too (rename is atomic; without the fsyncs a power cut could still
    leave an empty file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def read_state(path: Path) -> tuple[str | None, str]:
    """(text, '') of a UTF-8 state file, (None, '') if there is none, or (None, reason) if it cannot be
    read as text (binary garbage, a directory, no permission)."""
    try:
        return path.read_text(encoding="utf-8"), ""
    except FileNotFoundError:
        return None, ""
    except UnicodeDecodeError:
        return None, f"{path}: not a text file"
    except OSError as exc:
        return None, f"{path}: unreadable ({exc.strerror or exc})"
