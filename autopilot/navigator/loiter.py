"""LOITER: circle where the aircraft is at entry, at WP_LOITER_RAD and the altitude then."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep


class LoiterMode(NavMode):
    number = Mode.LOITER

    def enter(self, nav, here):
        return NavStep(PathTarget(Orbit(here.position, nav.params["WP_LOITER_RAD"]), here.alt_m))
