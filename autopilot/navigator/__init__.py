"""Navigation: each flight mode (one module each, see registry.py) turns its state into a path target
for guidance; AUTO runs the mission through the mission-command registry (commands/)."""

from __future__ import annotations

from autopilot.navigator.core import Navigator
from autopilot.navigator.registry import MODES

__all__ = ["MODES", "Navigator"]
