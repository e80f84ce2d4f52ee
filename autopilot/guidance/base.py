"""What guidance takes and gives: a path target in, a course reference out.

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from autopilot.guidance.paths import Line, Orbit


@dataclass(frozen=True, slots=True)
class PathTarget:
    """What the navigator asks guidance to fly: a path and the altitude above home (m) to hold."""

    path: Line | Orbit
    alt_m: float


@dataclass(frozen=True, slots=True)
class GuidanceOutput:
    course_rad: float
    roll_ff_rad: float
    xtrack_m: float  # signed, + right of the path (outside an orbit)
    dist_to_target_m: float  # to the line's end b, or to the orbit's circle
    target_bearing_rad: float
    roll_limit_rad: float = math.pi / 2.0  # the largest roll the law lets the course loop ask


class GuidanceLaw(Protocol):
    """A path-following law. Built by its registry entry from the parameter store
    (``law = LAWS[name](params)``); reads its gains from there at every step."""

    def follow(
        self,
        path: Line | Orbit,
        p: tuple[float, float],
        speed_mps: float,
        course_rad: float,
        wind_ne: tuple[float, float] = (0.0, 0.0),
        airspeed_mps: float | None = None,
    ) -> GuidanceOutput:
        """Course reference for ``path`` at position ``p`` (ground speed m/s, ground course rad), with
        the estimated wind (north, east m/s, where the air moves) and the airspeed reference (m/s;
        None: AIRSPEED_CRUISE) for a law that uses them."""
        ...
