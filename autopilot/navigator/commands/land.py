"""NAV_LAND: the landing of autopilot/navigator/landing.py at the item's point, its approach from
where the previous item was reached (at the altitude the aircraft has when the item starts). A
landing that comes to rest completes the mission (the vehicle disarms). With position 0, 0 the land
point is straight ahead, LAND_SLOPE down (as the LAND mode's)."""

from __future__ import annotations

from autopilot.navigator.commands.base import MissionCommand, NavCommand, Verdict
from autopilot.navigator.landing import Landing
from mavwire.dialect import mav


class Land(NavCommand):
    commands = frozenset({mav.MAV_CMD_NAV_LAND})
    positional = True
    here_allowed = True

    def check(self, item):
        return MissionCommand.check(self, item)

    def start(self, run, nav, step):
        alt = nav.alt_m if nav.alt_m == nav.alt_m else 0.0
        if nav.item.x == 0 and nav.item.y == 0:
            return Landing.ahead(step.position, step.alt_m, step.course_rad, step.params)
        start = run.prev_point if run.prev_point is not None else step.position
        return Landing(tuple(start), step.alt_m, nav.point, alt)

    def verify(self, run, nav, landing, step):
        target, done = landing.step(step)
        return Verdict(target, done, nav.point, "landed" if done else None)
