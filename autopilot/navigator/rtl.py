"""RTL: circle home at WP_LOITER_RAD and RTL_ALT, or the nearest rally point at its altitude; or, as
ArduPlane's RTL_AUTOLAND, come home and land there.

The landing at home (RTL_AUTOLAND 1, or an RTL the battery failsafe asked for:
:attr:`RtlMode.land_next`) is the landing of autopilot/navigator/landing.py with home as its land
point and its approach along the line from home out towards where the aircraft was when RTL began:
the approach starts
``RTL_ALT / tan(LAND_SLOPE)`` out from home (so the glide is LAND_SLOPE from RTL_ALT). The aircraft
first flies at RTL_ALT to that start (straight on towards home when it is farther out; out, then a
turn at WP_LOITER_RAD until it heads for home, when it is closer), then flies the approach from
there, flare, touchdown and roll-out; at rest the vehicle disarms (a
:class:`~autopilot.navigator.base.Landed` report).
"""

from __future__ import annotations

import math

from autopilot.guidance import Line, Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import Landed, NavMode, NavStep, Text
from autopilot.navigator.landing import Landing
from mavwire.dialect import mav

HOME = (0.0, 0.0)
#: the approach begins once the course is within this of the bearing to home (rad)
ALIGNED_RAD = math.radians(15.0)


def approach_run_m(params) -> float:
    """Distance (m) from home at which a landing at home begins its glide down from RTL_ALT."""
    return params["RTL_ALT"] / math.tan(math.radians(params["LAND_SLOPE"]))


class RtlMode(NavMode):
    number = Mode.RTL

    def __init__(self) -> None:
        #: set before switching to RTL: this RTL lands at home (taken and cleared on entry)
        self.land_next = False
        #: the RTL being flown lands at home
        self.autoland = False
        self.landing: Landing | None = None
        self._approach_start: tuple[float, float] | None = None
        self._leg: Line | None = None
        self._turning = False
        self._landed = False

    def enter(self, nav, here):
        self.autoland = self.land_next or nav.params["RTL_AUTOLAND"] == 1
        self.land_next = False
        self.landing = None
        self._turning = False
        self._landed = False
        if self.autoland:
            return NavStep(self._return_leg(nav, here))
        radius = nav.params["WP_LOITER_RAD"]
        if nav.rally_points:
            n, e, alt = min(
                nav.rally_points,
                key=lambda p: (p[0] - here.position[0]) ** 2 + (p[1] - here.position[1]) ** 2,
            )
            return NavStep(PathTarget(Orbit((n, e), radius), alt))
        return NavStep(PathTarget(Orbit(HOME, radius), nav.params["RTL_ALT"]))

    def _return_leg(self, nav, here) -> PathTarget:
        """The leg at RTL_ALT from here to the approach's start, on the ray from home through here."""
        n, e = here.position
        d = math.hypot(n, e)
        if d > 1.0:
            un, ue = n / d, e / d
        else:  # over home: the approach comes in from behind, along the course flown
            un, ue = -math.cos(here.course_rad), -math.sin(here.course_rad)
        run = approach_run_m(nav.params)
        self._approach_start = (run * un, run * ue)
        self._leg = Line(tuple(here.position), self._approach_start, (HOME,))
        return PathTarget(self._leg, nav.params["RTL_ALT"])

    def step(self, nav, step):
        if not self.autoland:
            return NavStep()
        if self.landing is None:
            if not self._turning and not self._leg_done(step):
                return NavStep()
            n, e = step.position
            off = _wrap(math.atan2(-e, -n) - step.course_rad)
            if abs(off) > ALIGNED_RAD:
                if self._turning:
                    return NavStep()
                # heading away from home: turn (towards home's side) on a circle until it heads home
                self._turning = True
                radius = nav.params["WP_LOITER_RAD"]
                side = 1.0 if off > 0 else -1.0  # + : home is to the right
                right = step.course_rad + side * math.pi / 2
                centre = (n + radius * math.cos(right), e + radius * math.sin(right))
                return NavStep(PathTarget(Orbit(centre, radius, ccw=side < 0), nav.params["RTL_ALT"]))
            self.landing = Landing(tuple(step.position), step.alt_m, HOME, 0.0)
            text = Text(mav.MAV_SEVERITY_INFO, "RTL: landing at home")
            return NavStep(self.landing.approach_target(), None, [text])
        target, done = self.landing.step(step)
        if done and not self._landed:
            self._landed = True
            return NavStep(target, None, [Text(mav.MAV_SEVERITY_INFO, "landed"), Landed()])
        return NavStep(target)

    def _leg_done(self, step) -> bool:
        """The return leg's end is reached (within WP_RADIUS, or passed along the leg)."""
        (n0, e0), (n1, e1) = self._leg.a, self._leg.b
        dn, de = n1 - n0, e1 - e0
        length = math.hypot(dn, de)
        n, e = step.position
        if math.hypot(n1 - n, e1 - e) <= step.wp_radius_m or length < 1e-6:
            return True
        return ((n - n0) * dn + (e - e0) * de) / length >= length

    @property
    def landing_begun(self) -> bool:
        """The landing at home is being flown (past the return leg)."""
        return self.autoland and self.landing is not None


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
