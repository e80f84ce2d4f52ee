"""NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME: circle the item's position.

The radius is |param3| (at least 1 m, else WP_LOITER_RAD), counter-clockwise when param3 < 0. Turns
and time count from the capture, when the aircraft is within :data:`LOITER_CAPTURE_M` of the circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Orbit, PathTarget
from autopilot.navigator.commands.base import NavCommand, Verdict
from mavwire.dialect import mav

LOITER_CAPTURE_M = 10.0


@dataclass
class LoiterState:
    """One loiter's progress: the orbit and altitude flown, when it was captured (HIL s), the angle
    turned since (rad) and the last phase seen (rad)."""

    orbit: Orbit
    alt_m: float
    captured_s: float | None = None
    angle_rad: float = 0.0
    last_phase: float | None = None

    def capture(self, p, time_s: float, immediately: bool = False) -> bool:
        """True once captured (``immediately``: captured at the first step)."""
        if self.captured_s is None:
            if (
                abs(math.dist(p, self.orbit.center) - self.orbit.radius) > LOITER_CAPTURE_M
                and not immediately
            ):
                return False
            self.captured_s = time_s
        return True

    def turned(self, p) -> float:
        """Accumulate the angle turned around the centre up to ``p``; returns the total (rad)."""
        c = self.orbit.center
        phase = math.atan2(p[1] - c[1], p[0] - c[0])
        if self.last_phase is not None:
            step = (phase - self.last_phase + math.pi) % (2 * math.pi) - math.pi
            self.angle_rad += abs(step)
        self.last_phase = phase
        return self.angle_rad


class Loiter(NavCommand):
    commands = frozenset(
        {mav.MAV_CMD_NAV_LOITER_UNLIM, mav.MAV_CMD_NAV_LOITER_TURNS, mav.MAV_CMD_NAV_LOITER_TIME}
    )
    positional = True

    def start(self, run, nav, step):
        return LoiterState(self._orbit(nav, step), nav.alt_m)

    @staticmethod
    def _orbit(nav, step) -> Orbit:
        r = nav.item.param3
        radius = abs(r) if math.isfinite(r) and abs(r) >= 1.0 else step.loiter_radius_m
        return Orbit(nav.point, radius, math.isfinite(r) and r < 0)

    def verify(self, run, nav, state, step):
        state.orbit = self._orbit(nav, step)  # WP_LOITER_RAD may change while it loiters
        target = PathTarget(state.orbit, state.alt_m)
        p, cmd, item = step.position, nav.item.command, nav.item
        if not state.capture(p, step.time_s) or cmd == mav.MAV_CMD_NAV_LOITER_UNLIM:
            done = False
        elif cmd == mav.MAV_CMD_NAV_LOITER_TIME:
            done = step.time_s - state.captured_s >= max(0.0, item.param1)
        else:
            done = state.turned(p) >= 2 * math.pi * item.param1
        return Verdict(target, done, state.orbit.center)
