"""TAKEOFF: the take-off of autopilot/navigator/commands/takeoff.py up to TKOFF_ALT, then LOITER."""

from __future__ import annotations

from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep, Text
from autopilot.navigator.commands.takeoff import Climb
from mavwire.dialect import mav


class TakeoffMode(NavMode):
    number = Mode.TAKEOFF

    def enter(self, nav, here):
        return NavStep(Climb(here.position, here.course_rad, nav.params["TKOFF_ALT"]).target)

    def step(self, nav, step):
        # against TKOFF_ALT now: a NAV_TAKEOFF command may raise it while the climb is on
        if Climb(step.position, step.course_rad, nav.params["TKOFF_ALT"]).done(step.alt_m):
            return NavStep(None, Mode.LOITER, [Text(mav.MAV_SEVERITY_INFO, "takeoff complete")])
        return NavStep()
