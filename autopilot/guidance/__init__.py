"""Guidance: turns the navigator's path target into a course reference and a roll feed-forward.

Each law is one module registered in :data:`LAWS` by name; the vehicle builds the one its
configuration names (``LAWS[name](params)``). A new law is one new module plus one line below.
"""

from __future__ import annotations

from autopilot.guidance.base import GuidanceLaw, GuidanceOutput, PathTarget
from autopilot.guidance.npfg import Npfg
from autopilot.guidance.paths import Line, Orbit
from autopilot.guidance.vector_field import VectorField
from autopilot.guidance.wind_field import GroundSpeedField
from autopilot.registry import Registry

LAWS: Registry = Registry("guidance law")
LAWS.register("vector_field", VectorField)
LAWS.register("wind_field", GroundSpeedField)
LAWS.register("npfg", Npfg)

__all__ = ["LAWS", "GuidanceLaw", "GuidanceOutput", "Line", "Orbit", "PathTarget"]
