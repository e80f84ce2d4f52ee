"""The one mission store: the accepted item list, persisted to a file.

A new list replaces the stored one only through :meth:`MissionStore.replace`, which the transfer
protocol calls after a complete upload that passed :func:`check_mission`; so a failed or partial
upload never touches what is stored or on disk.
"""

from __future__ import annotations

import json
from pathlib import Path

from autopilot.mission.checks import check_mission
from autopilot.state_files import read_state, write_atomic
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
        if self.path is None:
            return ""
        text, problem = read_state(self.path)
        if text is None:
            return f"mission file {problem}" if problem else ""
        try:
            data = json.loads(text)
            items = [MissionItem.from_dict(d) for d in data["items"]]
        except (ValueError, KeyError, TypeError, AttributeError, OverflowError, RecursionError) as exc:
            return f"mission file {self.path}: unreadable ({exc})"
        result, reason = check_mission(items)
        if result != mav.MAV_MISSION_ACCEPTED:
            return f"mission file {self.path}: {reason}"
        self.items = tuple(items)
        self.version += 1
        return ""

    def replace(self, items: list[MissionItem]) -> None:
        """Install an already validated list and persist it (:func:`write_atomic`)."""
        self.items = tuple(items)
        self.version += 1
        if self.path is not None:
            record = {"format": "cropwing-mission-1", "items": [i.to_dict() for i in items]}
            write_atomic(self.path, json.dumps(record, indent=1))
