"""The one mission store: the accepted item list, persisted to a file.

A new list replaces the stored one only through :meth:`MissionStore.replace`, which the transfer
protocol calls after a complete upload that passed :func:`check_mission`; so a failed or partial
upload never touches what is stored or on disk.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from autopilot.mission.checks import check_mission
from mavwire.dialect import mav
from mavwire.mission import MissionItem


class MissionStore:
    """Items of the mission list (mission_type 0). ``path``: file to persist to, or None."""

    def __init__(self, path: Path | None = None) -> None:
        self.path = path
        self.items: tuple[MissionItem, ...] = ()
        #: bumped on every replace, so the navigator notices a new mission
        self.version = 0

    def load(self) -> str:
        """Read the persisted mission; returns '' or a one-line reason it was not loaded."""
        if self.path is None or not self.path.exists():
            return ""
        try:
            data = json.loads(self.path.read_text())
            items = [MissionItem.from_dict(d) for d in data["items"]]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            return f"mission file {self.path}: unreadable ({exc})"
        result, reason = check_mission(items)
        if result != mav.MAV_MISSION_ACCEPTED:
            return f"mission file {self.path}: {reason}"
        self.items = tuple(items)
        self.version += 1
        return ""

    def replace(self, items: list[MissionItem]) -> None:
        """Install an already validated list and persist it (atomically: write then rename)."""
        self.items = tuple(items)
        self.version += 1
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"format": "cropwing-mission-1", "items": [i.to_dict() for i in items]}, indent=1)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=".mission-")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, self.path)
