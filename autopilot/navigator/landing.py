"""A fixed-wing landing, as NAV_LAND and the LAND mode fly it (after ArduPlane's LAND_* sequence).

Approach: the line from where the approach begins (the previous waypoint, or here) through the land
point and on beyond it, the altitude reference on the straight glide path from the approach's start
altitude down to the land point's, at LAND_ARSPD. Flare: from LAND_FLARE_ALT above the land point,
throttle off, the pitch LAND_PITCH_DEG held, the altitude reference descending at LAND_FLARE_SINK
from where the flare began. The flare is short by default (1 m): without power the MH850's elevons
cannot hold the nose up for long as the speed decays. Touchdown (within :data:`TOUCHDOWN_M` of the
land point's height): roll-out on the belly, throttle off, the controller still holding the
attitude. At rest (ground speed below :data:`REST_SPEED_MPS`) it is landed; after LAND_DISARMDELAY s
at rest the landing is complete and the vehicle disarms. Pure: positions in the home NED frame
(north, east m), altitudes above home (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.guidance import Line
from autopilot.navigator.phases import Phase, PhaseTarget

#: height above the land point (m) at or below which the aircraft has touched down
TOUCHDOWN_M = 0.15
#: ground speed (m/s) below which a landed aircraft is at rest
REST_SPEED_MPS = 1.0
#: the approach line runs on this far beyond the land point (m), so the roll-out keeps its course
RUN_ON_M = 1000.0


@dataclass(slots=True)
class Landing:
    """One landing: the approach from ``start`` at ``start_alt_m`` to ``point`` at ``alt_m``."""

    start: tuple[float, float]
    start_alt_m: float
    point: tuple[float, float]
    alt_m: float
    phase: Phase = Phase.APPROACH
    flare_from: tuple[float, float] | None = None  # (time s, altitude m) where the flare began
    rest_since_s: float | None = None

    @classmethod
    def ahead(cls, position, alt_m: float, course_rad: float, params) -> Landing:
        """A landing straight ahead on ``course_rad`` from here, down LAND_SLOPE to the ground."""
        run = max(alt_m, 0.0) / math.tan(math.radians(params["LAND_SLOPE"]))
        point = (position[0] + run * math.cos(course_rad), position[1] + run * math.sin(course_rad))
        return cls(tuple(position), alt_m, point, 0.0)

    def _line(self) -> Line:
        dn, de = self.point[0] - self.start[0], self.point[1] - self.start[1]
        length = math.hypot(dn, de)
        if length < 1e-6:
            return Line(self.start, self.point)
        beyond = (self.point[0] + RUN_ON_M * dn / length, self.point[1] + RUN_ON_M * de / length)
        return Line(self.start, beyond)

    def approach_target(self) -> PhaseTarget:
        """The approach from its start (what to fly before the first step)."""
        return PhaseTarget(self._line(), self.start_alt_m, Phase.APPROACH)

    def glide_alt_m(self, position) -> float:
        """The glide path's altitude above home at ``position``: linear in the distance still to go
        along the approach (the land point's altitude at and beyond it)."""
        dn, de = self.point[0] - self.start[0], self.point[1] - self.start[1]
        length = math.hypot(dn, de)
        if length < 1e-6:
            return self.alt_m
        to_go = ((self.point[0] - position[0]) * dn + (self.point[1] - position[1]) * de) / length
        share = min(max(to_go / length, 0.0), 1.0)
        return self.alt_m + (self.start_alt_m - self.alt_m) * share

    def step(self, step) -> tuple[PhaseTarget, bool]:
        """The target at this guidance step (``step``: a StepInput with its params), and whether the
        landing is complete (landed and at rest for LAND_DISARMDELAY)."""
        prm = step.params
        height = step.alt_m - self.alt_m
        if self.phase in (Phase.APPROACH, Phase.FLARE) and height <= TOUCHDOWN_M:
            self.phase = Phase.ROLLOUT
        if self.phase is Phase.APPROACH and height <= prm["LAND_FLARE_ALT"]:
            self.phase = Phase.FLARE
            self.flare_from = (step.time_s, step.alt_m)
        line = self._line()
        if self.phase is Phase.APPROACH:
            return PhaseTarget(
                line, self.glide_alt_m(step.position), Phase.APPROACH, None, prm["LAND_ARSPD"]
            ), False
        if self.phase is Phase.FLARE:
            t0, h0 = self.flare_from
            alt = max(h0 - prm["LAND_FLARE_SINK"] * (step.time_s - t0), self.alt_m - 1.0)
            pitch = math.radians(prm["LAND_PITCH_DEG"])
            return PhaseTarget(line, alt, Phase.FLARE, pitch, prm["LAND_ARSPD"]), False
        if step.ground_speed_mps < REST_SPEED_MPS:
            if self.rest_since_s is None:
                self.rest_since_s = step.time_s
            self.phase = Phase.LANDED
        elif self.phase is Phase.LANDED:
            self.rest_since_s, self.phase = None, Phase.ROLLOUT  # sliding again (wind, a gust)
        done = self.phase is Phase.LANDED and step.time_s - self.rest_since_s >= prm["LAND_DISARMDELAY"]
        return PhaseTarget(line, self.alt_m, self.phase), done
