"""RTL: circle home at WP_LOITER_RAD and RTL_ALT, or the nearest rally point at its altitude."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep


class RtlMode(NavMode):
    number = Mode.RTL

    def enter(self, nav, here):
        radius = nav.params["WP_LOITER_RAD"]
        if nav.rally_points:
            n, e, alt = min(
                nav.rally_points,
                key=lambda p: (p[0] - here.position[0]) ** 2 + (p[1] - here.position[1]) ** 2,
            )
            return NavStep(PathTarget(Orbit((n, e), radius), alt))
        return NavStep(PathTarget(Orbit((0.0, 0.0), radius), nav.params["RTL_ALT"]))
