"""TAKEOFF: the take-off of autopilot/navigator/commands/takeoff.py up to TKOFF_ALT at TKOFF_LVL_PITCH
(a launch first when on the ground), then LOITER."""

from __future__ import annotations

import math

from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep, Text
from autopilot.navigator.commands.takeoff import Climb, course_hold
from autopilot.navigator.phases import Phase, PhaseTarget
from mavwire.dialect import mav


class TakeoffMode(NavMode):
    number = Mode.TAKEOFF

    def __init__(self) -> None:
        self.climb: Climb | None = None

    def enter(self, nav, here):
        self.climb = Climb(nav.params["TKOFF_ALT"], math.radians(nav.params["TKOFF_LVL_PITCH"]))
        # the first step decides launch or climb-out (it knows the ground speed); until then, climb
        return NavStep(
            PhaseTarget(course_hold(here.position, here.course_rad), self.climb.alt_m, Phase.CLIMB)
        )

    def step(self, nav, step):
        climb = self.climb
        climb.alt_m = nav.params["TKOFF_ALT"]  # a NAV_TAKEOFF command may raise it while the climb is on
        target = climb.step(step, nav.params["TKOFF_THR_MINSPD"])
        if climb.done(step.alt_m):
            return NavStep(None, Mode.LOITER, [Text(mav.MAV_SEVERITY_INFO, "takeoff complete")])
        return NavStep(target)
