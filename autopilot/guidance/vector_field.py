"""The vector-field guidance law: course reference from a straight line or an orbit.

Beard & McLain's vector field: far from a line the commanded course approaches the path course
offset by chi_inf; the offset shrinks smoothly as the cross-track error goes to zero, so the
aircraft converges without overshoot for a course loop that is faster than the field. Orbits add the
roll feed-forward atan(V^2 / (g R)) the circle needs by itself.

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.constants import g as G

from autopilot.guidance.base import GuidanceOutput
from autopilot.guidance.paths import Line, Orbit, cross_track, path_profile, wrap_pi

FF_FADE_START_M, FF_FADE_END_M = 15.0, 45.0


@dataclass(frozen=True, slots=True)
class GuidanceGains:
    """Vector-field gains (parameters GUID_*).

    chi_inf_rad: course offset from the path far from it (rad); k_path: line transition gain (1/m);
    k_orbit: orbit transition gain (-); ff_gain: scale of the roll feed-forward (-); lead_s: how far
    ahead turns are read (s); rate_gain: scale of the field's own course-rate feed-forward (-).
    """

    chi_inf_rad: float
    k_path: float
    k_orbit: float
    ff_gain: float
    lead_s: float = 0.0
    rate_gain: float = 0.0


def follow_line(
    line: Line,
    p: tuple[float, float],
    gains: GuidanceGains,
    speed_mps: float = 0.0,
    course_rad: float | None = None,
) -> GuidanceOutput:
    """Course reference and roll feed-forward for the leg ``line.a`` -> ``line.b`` at position ``p``.

    The cross-track error is taken on the current leg; the path course is read where the aircraft
    is along the leg (and the waypoints after it), the curvature ``gains.lead_s`` seconds ahead, so
    the roll for a turn is asked for before the turn begins (the roll loop needs that long to get
    there) while the course reference does not cut the corner. With the
    aircraft's ground course given, the feed-forward also carries the rate at which the field's
    course command changes, so the course loop does not lag its own reference (Beard & McLain's
    field converges for a course loop that tracks both the command and its rate).
    """
    xtrack, along = cross_track(line.a, line.b, p)
    chi_leg = math.atan2(line.b[1] - line.a[1], line.b[0] - line.a[0])
    if line.ahead:
        points = (line.a, line.b, *line.ahead)
        chi_path, _ = path_profile(points, max(along, 0.0))
        _, curvature = path_profile(points, max(along, 0.0) + speed_mps * gains.lead_s)
    else:
        chi_path, curvature = chi_leg, 0.0
    gain = gains.chi_inf_rad * (2.0 / math.pi)
    course = wrap_pi(chi_path - gain * math.atan(gains.k_path * xtrack))
    # the path's own turn rate belongs to flying the path: it fades out with distance from it, else
    # far off the path it would hold a bank the course loop must fight
    near = min(1.0, max(0.0, (FF_FADE_END_M - abs(xtrack)) / (FF_FADE_END_M - FF_FADE_START_M)))
    rate = near * curvature * speed_mps
    if course_rad is not None:
        xtrack_rate = speed_mps * math.sin(course_rad - chi_leg)
        rate -= gains.rate_gain * gain * gains.k_path / (1.0 + (gains.k_path * xtrack) ** 2) * xtrack_rate
    roll_ff = gains.ff_gain * math.atan(speed_mps * rate / G)
    dist = math.hypot(line.b[0] - p[0], line.b[1] - p[1])
    bearing = math.atan2(line.b[1] - p[1], line.b[0] - p[0])
    return GuidanceOutput(course, roll_ff, xtrack, dist, bearing)


def follow_orbit(
    orbit: Orbit,
    p: tuple[float, float],
    speed_mps: float,
    gains: GuidanceGains,
    course_rad: float | None = None,
) -> GuidanceOutput:
    """Course reference and roll feed-forward for ``orbit`` at position ``p`` (ground speed m/s).

    Without the aircraft's course, the feed-forward is the circle's own bank near the circle; with
    it, the rate of the field's course command (the circle's turn rate included).
    """
    dn, de = p[0] - orbit.center[0], p[1] - orbit.center[1]
    d = math.hypot(dn, de)
    phase = math.atan2(de, dn)
    lam = -1.0 if orbit.ccw else 1.0
    error = d - orbit.radius
    scaled = gains.k_orbit * error / orbit.radius
    course = wrap_pi(phase + lam * (math.pi / 2.0 + math.atan(scaled)))
    if course_rad is None:
        # feed-forward only near the circle: far away the aircraft flies a straight approach
        near = max(0.0, 1.0 - abs(error) / orbit.radius)
        rate = lam * near * speed_mps / orbit.radius
    else:
        d_eff = max(d, 0.5 * orbit.radius)  # the phase rate is singular at the centre
        phase_rate = speed_mps * math.sin(course_rad - phase) / d_eff
        d_rate = speed_mps * math.cos(course_rad - phase)
        field = gains.rate_gain * lam * gains.k_orbit / orbit.radius / (1.0 + scaled * scaled)
        rate = phase_rate + field * d_rate
    roll_ff = gains.ff_gain * math.atan(speed_mps * rate / G)
    bearing = math.atan2(-de, -dn)
    return GuidanceOutput(course, roll_ff, error, abs(error), bearing)


def follow_path(
    path: Line | Orbit, p: tuple[float, float], speed_mps: float, course_rad: float, gains: GuidanceGains
) -> GuidanceOutput:
    """:func:`follow_orbit` or :func:`follow_line`, whichever ``path`` is."""
    if isinstance(path, Orbit):
        return follow_orbit(path, p, speed_mps, gains, course_rad)
    return follow_line(path, p, gains, speed_mps, course_rad)


def gains_from_params(params) -> GuidanceGains:
    """The GUID_* parameters (angles in degrees there) as vector-field gains."""
    return GuidanceGains(
        math.radians(params["GUID_CHI_INF"]),
        params["GUID_K_PATH"],
        params["GUID_K_ORBIT"],
        params["GUID_FF_GAIN"],
        params["GUID_LEAD"],
        params["GUID_RATE_FF"],
    )


class VectorField:
    """The vector-field law on the parameter store ``params`` (GUID_* read at every step)."""

    def __init__(self, params) -> None:
        self._params = params

    def follow(
        self,
        path: Line | Orbit,
        p: tuple[float, float],
        speed_mps: float,
        course_rad: float,
        wind_ne: tuple[float, float] = (0.0, 0.0),
        airspeed_mps: float | None = None,
    ) -> GuidanceOutput:
        """The field ignores the wind and the airspeed (its GUID_* gains are for still air)."""
        return follow_path(path, p, speed_mps, course_rad, gains_from_params(self._params))
