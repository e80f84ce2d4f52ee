"""LAND: land straight ahead (autopilot/navigator/landing.py): the land point LAND_SLOPE down from
where the mode was entered, on the course flown then. MAVSDK's ``action.land`` (MAV_CMD_NAV_LAND)
comes here when the mission has no DO_LAND_START sequence."""

from __future__ import annotations

from autopilot.modes import Mode
from autopilot.navigator.base import Landed, NavMode, NavStep, Text
from autopilot.navigator.landing import Landing
from mavwire.dialect import mav


class LandMode(NavMode):
    number = Mode.LAND

    def __init__(self) -> None:
        self.landing: Landing | None = None

    def enter(self, nav, here):
        self.landing = Landing.ahead(here.position, here.alt_m, here.course_rad, nav.params)
        return NavStep(self.landing.approach_target())

    def step(self, nav, step):
        target, done = self.landing.step(step)
        if done:
            return NavStep(target, None, [Text(mav.MAV_SEVERITY_INFO, "landed"), Landed()])
        return NavStep(target)
