"""RTL: circle home at WP_LOITER_RAD and RTL_ALT, or the nearest rally point at its altitude; or, as
ArduPlane's RTL_AUTOLAND, come home and land there.

The landing at home (RTL_AUTOLAND 1, or any RTL once the battery failsafe level is LOW or above:
:attr:`RtlMode.battery_low`, set by autopilot/commander.py, whatever enters RTL then: the failsafe,
a fence breach's recovery, the GCS-loss failsafe, an operator) is flown as ArduPlane's landing
pattern of a NAV_LOITER_TO_ALT before a NAV_LAND (:func:`landing_pattern`): a final approach into
the wind estimated when RTL began (in air calmer than :data:`CALM_WIND_MPS`, along the line from
where the aircraft was then to home), from :func:`approach_height_m` (LAND_APPROACH_ALT, at most
RTL_ALT) at LAND_SLOPE, so it begins :func:`approach_run_m` out from home; and a loiter circle of
WP_LOITER_RAD tangent to that final where it begins, on the side of the final the aircraft was on.
The aircraft flies to the circle at RTL_ALT; within :data:`DESCENT_RADII` radii of its centre it
loiters down to the approach height (a landing phase already: below the envelope's mission floor, as
the final's glide is); at that height, on the tangent (course within :data:`ALIGNED_RAD` of the
final's, near the final's start) it leaves the circle and flies the landing of
autopilot/navigator/landing.py to home: the glide, flare, touchdown and roll-out; at rest the
vehicle disarms (a :class:`~autopilot.navigator.base.Landed` report). The whole landing stays within
about the approach run plus two loiter radii of home.

The loiter down is bounded: once at the approach height, after :data:`LOITER_TURNS_MAX` turns round
the circle without meeting the tangent's conditions (a strong wind that keeps the course off the
final's at the start), it leaves at the next pass of the final's start (its bearing from the circle's
centre) with the course within :data:`RELAXED_ALIGNED_RAD`, and after :data:`LOITER_TURNS_ANY` turns at
the next pass whatever the course; a status text says so. An RTL entered again while it is flying its
landing (the GCS-loss failsafe switches to RTL even in RTL) goes on with that landing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Orbit, PathTarget
from autopilot.modes import Mode
from autopilot.navigator.base import Landed, NavMode, NavStep, Text
from autopilot.navigator.landing import Landing
from autopilot.navigator.phases import Phase, PhaseTarget
from mavwire.dialect import mav

HOME = (0.0, 0.0)
#: the final begins once the course is within this of the final's (rad)
ALIGNED_RAD = math.radians(15.0)
#: a wind estimate below this (m/s) is too weak to choose the final's direction by
CALM_WIND_MPS = 1.0
#: the loiter down begins within this many loiter radii of the circle's centre
DESCENT_RADII = 2.0
#: the final may begin this high (m) above the approach height (the loiter's altitude hold settles)
HEIGHT_TOLERANCE_M = 3.0
#: the final begins within this share of the loiter radius of its planned start (the tangent point)
START_TOLERANCE = 0.5
#: turns round the loiter circle at the approach height before the final's conditions are relaxed
LOITER_TURNS_MAX = 2
#: the course tolerance (rad) of the final's start once the loiter has lasted LOITER_TURNS_MAX turns
RELAXED_ALIGNED_RAD = math.radians(45.0)
#: turns at the approach height after which the final begins at the next pass, whatever the course
LOITER_TURNS_ANY = 4


def approach_height_m(params) -> float:
    """Height above home (m) from which an RTL landing's final glides down: LAND_APPROACH_ALT, but
    no higher than RTL_ALT (an aircraft does not climb to land)."""
    return min(params["LAND_APPROACH_ALT"], params["RTL_ALT"])


def approach_run_m(params) -> float:
    """Distance (m) from home at which the final of a landing at home begins its glide."""
    return approach_height_m(params) / math.tan(math.radians(params["LAND_SLOPE"]))


@dataclass(frozen=True, slots=True)
class Pattern:
    """A landing pattern at home: the final's course (rad from north), where the final begins
    (north, east m from home) and the loiter circle tangent to the final there."""

    final_course_rad: float
    final_start: tuple[float, float]
    loiter: Orbit


def landing_pattern(position, course_rad: float, wind_ne_mps, params) -> Pattern:
    """The pattern for a landing at home chosen with the aircraft at ``position`` (north, east m) on
    ``course_rad`` in the estimated wind ``wind_ne_mps`` (north, east m/s, the way the air moves)."""
    wn, we = wind_ne_mps
    n, e = position
    d = math.hypot(n, e)
    if math.hypot(wn, we) >= CALM_WIND_MPS:
        final = math.atan2(-we, -wn)  # into the wind
    elif d > 1.0:
        final = math.atan2(-e, -n)  # from where the aircraft is, towards home
    else:  # over home: on along the course flown
        final = course_rad
    un, ue = math.cos(final), math.sin(final)
    run = approach_run_m(params)
    start = (-run * un, -run * ue)
    # the circle on the aircraft's side of the final (right of it: clockwise), tangent at the start
    right = (n - start[0]) * -ue + (e - start[1]) * un >= 0.0
    side = 1.0 if right else -1.0
    radius = params["WP_LOITER_RAD"]
    centre = (start[0] - side * radius * ue, start[1] + side * radius * un)
    return Pattern(final, start, Orbit(centre, radius, ccw=not right))


class RtlMode(NavMode):
    number = Mode.RTL

    def __init__(self) -> None:
        #: the battery failsafe level is LOW or above (the commander sets it; a level stays): every
        #: RTL from now on lands at home, whatever enters it
        self.battery_low = False
        #: the RTL being flown lands at home
        self.autoland = False
        #: the landing pattern of an RTL that lands (chosen on entry)
        self.pattern: Pattern | None = None
        self.landing: Landing | None = None
        self._descending = False
        self._landed = False
        #: the path target this mode gave last (an entry while it is still the navigator's: RTL again)
        self._given = None
        #: the loiter at the approach height: turns flown (rad round the centre), bearing last step
        self._circled_rad: float | None = None
        self._bearing_rad: float | None = None
        self._overdue = False

    def enter(self, nav, here):
        again = self._given is not None and nav.target is self._given
        if again and self.landing_begun and not self._landed:
            return NavStep(self._given)  # RTL again while landing: that landing goes on
        self.autoland = self.battery_low or nav.params["RTL_AUTOLAND"] == 1
        self.landing = None
        self._descending = False
        self._landed = False
        self._circled_rad = self._bearing_rad = None
        self._overdue = False
        if self.autoland:
            self.pattern = landing_pattern(here.position, here.course_rad, here.wind_ne_mps, nav.params)
            return self._give(NavStep(PathTarget(self.pattern.loiter, nav.params["RTL_ALT"])))
        radius = nav.params["WP_LOITER_RAD"]
        if nav.rally_points:
            n, e, alt = min(
                nav.rally_points,
                key=lambda p: (p[0] - here.position[0]) ** 2 + (p[1] - here.position[1]) ** 2,
            )
            return self._give(NavStep(PathTarget(Orbit((n, e), radius), alt)))
        return self._give(NavStep(PathTarget(Orbit(HOME, radius), nav.params["RTL_ALT"])))

    def _give(self, answer: NavStep) -> NavStep:
        if answer.target is not None:
            self._given = answer.target
        return answer

    def step(self, nav, step):
        if not self.autoland:
            return NavStep()
        if self.landing is None:
            return self._give(self._loiter_step(nav, step))
        target, done = self.landing.step(step)
        if done and not self._landed:
            self._landed = True
            return self._give(NavStep(target, None, [Text(mav.MAV_SEVERITY_INFO, "landed"), Landed()]))
        return self._give(NavStep(target))

    def _loiter_step(self, nav, step) -> NavStep:
        """To the loiter circle, down it to the approach height, and out on the final's tangent."""
        loiter = self.pattern.loiter
        n, e = step.position
        if not self._descending:
            off_centre = math.hypot(n - loiter.center[0], e - loiter.center[1])
            if off_centre > DESCENT_RADII * loiter.radius:
                return NavStep()
            self._descending = True
            height = approach_height_m(nav.params)
            text = Text(mav.MAV_SEVERITY_INFO, "RTL: landing at home")
            return NavStep(PhaseTarget(loiter, height, Phase.APPROACH), None, [text])
        sn, se = self.pattern.final_start
        low_enough = step.alt_m <= approach_height_m(nav.params) + HEIGHT_TOLERANCE_M
        off_course = abs(_wrap(step.course_rad - self.pattern.final_course_rad))
        at_start = math.hypot(n - sn, e - se) <= START_TOLERANCE * loiter.radius
        passed_start = self._count_turns(step.position, low_enough)
        on_tangent = low_enough and off_course <= ALIGNED_RAD and at_start
        bounded = self._overdue and passed_start and off_course <= self._tolerance()
        if not (on_tangent or bounded):
            circled = self._circled_rad
            if self._overdue or circled is None or circled < 2.0 * math.pi * LOITER_TURNS_MAX:
                return NavStep()
            self._overdue = True
            text = (
                f"RTL: not lined up after {LOITER_TURNS_MAX} turns at the approach height, "
                "final on the next pass"
            )
            return NavStep(None, None, [Text(mav.MAV_SEVERITY_WARNING, text)])
        self.landing = Landing(tuple(step.position), step.alt_m, HOME, 0.0)
        course = round(math.degrees(self.pattern.final_course_rad)) % 360
        text = Text(mav.MAV_SEVERITY_INFO, f"RTL: final approach, course {course} deg")
        return NavStep(self.landing.approach_target(), None, [text])

    def _count_turns(self, position, low_enough: bool) -> bool:
        """Count the angle flown round the loiter circle's centre from the first step at the approach
        height on; True when this step passed the final's start (its bearing from the centre)."""
        loiter = self.pattern.loiter
        sn, se = self.pattern.final_start
        cn, ce = loiter.center
        bearing = math.atan2(position[1] - ce, position[0] - cn)
        before, self._bearing_rad = self._bearing_rad, bearing
        if self._circled_rad is None:
            if low_enough:
                self._circled_rad = 0.0
            return False
        swept = _wrap(bearing - before)
        self._circled_rad += abs(swept)
        to_start = _wrap(math.atan2(se - ce, sn - cn) - before)
        return swept != 0.0 and 0.0 < to_start * math.copysign(1.0, swept) <= abs(swept)

    def _tolerance(self) -> float:
        """The course tolerance (rad) of an overdue final's start: relaxed, then any course."""
        if self._circled_rad >= 2.0 * math.pi * LOITER_TURNS_ANY:
            return math.pi
        return RELAXED_ALIGNED_RAD

    @property
    def landing_begun(self) -> bool:
        """The landing at home is being flown (the loiter down to the approach height, or after)."""
        return self.autoland and (self._descending or self.landing is not None)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
