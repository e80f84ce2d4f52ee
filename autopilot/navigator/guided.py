"""GUIDED: circle the DO_REPOSITION target (or where the aircraft is, before one) at WP_LOITER_RAD."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import NavMode, NavStep


class GuidedMode(NavMode):
    number = Mode.GUIDED

    def __init__(self) -> None:
        #: (north m, east m, altitude m above home) of the last DO_REPOSITION
        self.target: tuple[float, float, float] | None = None

    def enter(self, nav, here):
        n, e, a = self.target or (here.position[0], here.position[1], here.alt_m)
        return NavStep(PathTarget(Orbit((n, e), nav.params["WP_LOITER_RAD"]), a))
