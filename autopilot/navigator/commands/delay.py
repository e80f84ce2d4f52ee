"""NAV_DELAY: circle where the aircraft is for param1 seconds (WP_LOITER_RAD, at the altitude then)."""

from __future__ import annotations

from autopilot.guidance import Orbit, PathTarget
from autopilot.navigator.commands.base import NavCommand, Verdict
from autopilot.navigator.commands.loiter import LoiterState
from mavwire.dialect import mav


class Delay(NavCommand):
    commands = frozenset({mav.MAV_CMD_NAV_DELAY})

    def start(self, run, nav, step):
        return LoiterState(Orbit(step.position, step.loiter_radius_m, False), step.alt_m)

    def verify(self, run, nav, state, step):
        state.orbit = Orbit(state.orbit.center, step.loiter_radius_m, False)
        state.capture(step.position, step.time_s, immediately=True)
        done = step.time_s - state.captured_s >= max(0.0, nav.item.param1)
        return Verdict(PathTarget(state.orbit, state.alt_m), done, state.orbit.center)
