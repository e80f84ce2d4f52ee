"""MANUAL and FBWA: hold the course flown at entry, at the altitude then (no stick input here)."""

from __future__ import annotations

from autopilot.guidance import PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep
from autopilot.navigator.commands.takeoff import course_hold


class CourseHoldMode(NavMode):
    def enter(self, nav, here):
        return NavStep(PathTarget(course_hold(here.position, here.course_rad), here.alt_m))


class ManualMode(CourseHoldMode):
    number = Mode.MANUAL


class FbwaMode(CourseHoldMode):
    number = Mode.FBWA
