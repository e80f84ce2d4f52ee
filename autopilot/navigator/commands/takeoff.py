"""NAV_TAKEOFF, and the take-off the TAKEOFF mode flies.

On the ground (the ground speed below TKOFF_THR_MINSPD at the start) a take-off is a launch: full
power (the plant's launcher fires on it, docs/hil-link.md) until the ground speed reaches
TKOFF_THR_MINSPD, then the climb-out. Airborne at the start, it is the climb-out alone. The climb-out
holds the course flown when it began, at the item's pitch (param1, else TKOFF_LVL_PITCH) up to the
item's altitude, complete within :data:`TAKEOFF_ALT_TOL_M` of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Line
from autopilot.navigator.commands.base import ACCEPTED, NavCommand, Verdict
from autopilot.navigator.phases import Phase, PhaseTarget
from mavwire.dialect import mav

TAKEOFF_ALT_TOL_M = 3.0
HOLD_DISTANCE_M = 10_000.0  # a course hold is a line this long ahead of where it began
#: the largest climb-out pitch an item may ask (deg)
PITCH_MAX_DEG = 45.0


def course_hold(start: tuple[float, float], course_rad: float) -> Line:
    """The line that holds ``course_rad`` from ``start`` (north, east m)."""
    ahead = (
        start[0] + HOLD_DISTANCE_M * math.cos(course_rad),
        start[1] + HOLD_DISTANCE_M * math.sin(course_rad),
    )
    return Line(start, ahead)


@dataclass(slots=True)
class Climb:
    """A take-off up to ``alt_m`` above home at ``pitch_rad``. ``launched`` once moving at the launch
    speed; ``start`` and ``course_rad``: where and on which course the climb-out began."""

    alt_m: float
    pitch_rad: float
    launched: bool = False
    start: tuple[float, float] = (0.0, 0.0)
    course_rad: float = 0.0

    def step(self, step, min_speed_mps: float) -> PhaseTarget:
        """The target at this guidance step (``step``: a StepInput)."""
        if not self.launched and step.ground_speed_mps >= min_speed_mps:
            self.launched = True
            self.start, self.course_rad = step.position, step.course_rad
        if not self.launched:
            return PhaseTarget(course_hold(step.position, step.course_rad), self.alt_m, Phase.LAUNCH)
        return PhaseTarget(course_hold(self.start, self.course_rad), self.alt_m, Phase.CLIMB, self.pitch_rad)

    def done(self, alt_m: float) -> bool:
        return self.launched and alt_m >= self.alt_m - TAKEOFF_ALT_TOL_M


def climb_pitch_rad(pitch_deg: float, params) -> float:
    """The climb-out pitch (rad) of an item's param1 (deg; 0 or not a number: TKOFF_LVL_PITCH)."""
    if not math.isfinite(pitch_deg) or pitch_deg <= 0:
        pitch_deg = params["TKOFF_LVL_PITCH"]
    return math.radians(pitch_deg)


class Takeoff(NavCommand):
    commands = frozenset({mav.MAV_CMD_NAV_TAKEOFF})
    positional = True
    here_allowed = True

    def check(self, item):
        result = super().check(item)
        if result[0] != ACCEPTED:
            return result
        if math.isfinite(item.param1) and not 0 <= item.param1 <= PITCH_MAX_DEG:
            return (
                mav.MAV_MISSION_INVALID_PARAM1,
                f"item {item.seq}: take-off pitch {item.param1:g} deg outside 0..{PITCH_MAX_DEG:g}",
            )
        return ACCEPTED, ""

    def start(self, run, nav, step):
        alt = nav.alt_m if math.isfinite(nav.alt_m) else step.params["TKOFF_ALT"]
        return Climb(alt, climb_pitch_rad(nav.item.param1, step.params))

    def verify(self, run, nav, climb, step):
        target = climb.step(step, step.params["TKOFF_THR_MINSPD"])
        if climb.done(step.alt_m):
            return Verdict(target, True, step.position)
        return Verdict(target)
