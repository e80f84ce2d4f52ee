"""NAV_TAKEOFF, and the take-off the TAKEOFF mode flies: hold the course flown at the start and climb.

The aircraft is airborne from the first tick (no ground roll here): a take-off is a climb on the
course held at its start, complete within :data:`TAKEOFF_ALT_TOL_M` of the target altitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Line, PathTarget
from autopilot.navigator.commands.base import NavCommand, Verdict
from mavwire.dialect import mav

TAKEOFF_ALT_TOL_M = 3.0
HOLD_DISTANCE_M = 10_000.0  # a course hold is a line this long ahead of where it began


def course_hold(start: tuple[float, float], course_rad: float) -> Line:
    """The line that holds ``course_rad`` from ``start`` (north, east m)."""
    ahead = (
        start[0] + HOLD_DISTANCE_M * math.cos(course_rad),
        start[1] + HOLD_DISTANCE_M * math.sin(course_rad),
    )
    return Line(start, ahead)


@dataclass(frozen=True, slots=True)
class Climb:
    """A take-off: the course hold from ``start`` on ``course_rad`` up to ``alt_m`` above home."""

    start: tuple[float, float]
    course_rad: float
    alt_m: float

    @property
    def target(self) -> PathTarget:
        return PathTarget(course_hold(self.start, self.course_rad), self.alt_m)

    def done(self, alt_m: float) -> bool:
        return alt_m >= self.alt_m - TAKEOFF_ALT_TOL_M


class Takeoff(NavCommand):
    commands = frozenset({mav.MAV_CMD_NAV_TAKEOFF})
    positional = True
    here_allowed = True

    def start(self, run, nav, step):
        return Climb(step.position, step.course_rad, nav.alt_m)

    def verify(self, run, nav, climb, step):
        if climb.done(step.alt_m):
            return Verdict(climb.target, True, step.position)
        return Verdict(climb.target)
