"""RTL: circle home at WP_LOITER_RAD and RTL_ALT."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep


class RtlMode(NavMode):
    number = Mode.RTL

    def enter(self, nav, here):
        return NavStep(PathTarget(Orbit((0.0, 0.0), nav.params["WP_LOITER_RAD"]), nav.params["RTL_ALT"]))
