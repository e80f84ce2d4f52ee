"""Wind-aware path following after NPFG (Stastny & Siegwart, IROS 2019), on the smooth path.

The path is the waypoint polyline made C1 by fillet arcs (smooth_path.py), or an orbit; the law
reads it where it is closest to the aircraft, so course and curvature are continuous from one leg
to the next. From the signed track error e and the track-error bound e_b = V_g T zeta (a ground-
speed aware look-ahead: the convergence rate in time, pi / (T zeta), is the same at every ground
speed) it builds a ground-frame bearing,

    e_bar = min(|e| / e_b, 1),  theta = (pi / 2) (1 - e_bar)^2,
    bearing = cos(theta) * (toward the path) + sin(theta) * (path tangent),

whose course is the course reference. The roll feed-forward is the lateral acceleration of the path
itself, kappa V_g^2 / cos(beta) with V_g and the crab beta that the estimated wind gives on the path
a moment ahead (a ground-fixed arc needs its steepest bank downwind), faded by the track proximity
sin^2(theta) and by the bearing feasibility, plus the rate of the bearing's own course (so the
course loop does not lag its reference and the aircraft joins the path without overshoot). The
feed-forward and the course loop's whole roll are limited to GUID_BANK_MAX (the plan's bank and a
margin) on the path where it needs no more; a path that does (an arc planned for less wind than
blows), and a recovery from well off the path, may have up to GUID_BANK_HARD; beyond that a turn is
flown wider and the bearing field brings the aircraft back without overshooting the path.

Slow over the ground (a head wind near the airspeed) a bank turns the course V_a / V_g times faster
than in still air, and a gust of the ground speed's size swings the measured course through tens of
degrees: a loop that may bank to its limit there rolls back and forth at it (measured: +-35..52 deg
at 1 Hz for 25 s, 20 m of height lost, 8 m/s from the east in moderate turbulence). So the course
loop's head-room above the feed-forward is scaled to the still-air course rate, tan(room) = tan(limit)
V_g / V_a, with V_g the ground speed the estimated wind gives along the course reference (not the
gusty measured one), never below LOW_SPEED_BANK_MIN_RAD; the path's own bank is not cut.

Bearing feasibility: F = sin^2((pi / 2) sat((V_a - w_perp) / 1.5 m/s)), with w_perp replaced by |w|
when the wind opposes the bearing; where F < 1 the course reference blends toward the ground course
of the air heading that minimises the drift (along sqrt(W^2 - V_a^2) b - w), so a wind at or above
the airspeed degrades the law smoothly instead of making it run away.

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2;
the wind is the (north, east) velocity of the air over the ground (m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.constants import g as G

from autopilot.guidance.base import GuidanceOutput
from autopilot.guidance.paths import Line, Orbit, wrap_pi
from autopilot.guidance.smooth_path import PathPoint, closest, course_at, vertex_s

#: width (m/s) of the airspeed margin over which the bearing feasibility fades from 1 to 0
FEASIBILITY_BUFFER_MPS = 1.5
#: ground speed (m/s) below which the track-error bound stops shrinking
MIN_BOUND_SPEED_MPS = 3.0
#: how much more bank (rad) than GUID_BANK_MAX a path must need before the law may ask more
HARD_BANK_MARGIN_RAD = math.radians(2.0)
#: smallest cos(crab) used in the feed-forward (a crab of 72 deg: the wind is near the airspeed)
MIN_COS_CRAB = 0.3
#: the least head-room (rad) above the path's own bank that slow flight leaves the course loop
LOW_SPEED_BANK_MIN_RAD = math.radians(10.0)
#: how many waypoints behind the current leg the law keeps in its polyline (see Npfg)
BEHIND_POINTS = 3


@dataclass(frozen=True, slots=True)
class NpfgGains:
    """period_s: the law's period T (s); damping: zeta (-); lead_s: how far ahead (s of flight) the
    path's curvature is read for the feed-forward, about the roll loop's lag; ramp_s: over how long
    (s of flight) it is averaged, the duration of a bank ramp; bank_max_rad: the largest roll the law
    asks (rad) where the path needs no more, bank_hard_rad where it does; rate_gain: scale of the
    bearing-rate feed-forward (-)."""

    period_s: float
    damping: float
    lead_s: float
    ramp_s: float
    bank_max_rad: float
    bank_hard_rad: float
    rate_gain: float = 1.0


def gains_from_params(params) -> NpfgGains:
    """The GUID_NPFG_* / GUID_BANK_MAX parameters (angles in degrees there)."""
    return NpfgGains(
        params["GUID_NPFG_T"],
        params["GUID_NPFG_ZETA"],
        params["GUID_NPFG_LEAD"],
        params["GUID_NPFG_RAMP"],
        math.radians(params["GUID_BANK_MAX"]),
        math.radians(params["GUID_BANK_HARD"]),
        params["GUID_NPFG_RATE"],
    )


def feasibility(airspeed_mps: float, wind: tuple[float, float], bearing: tuple[float, float]) -> float:
    """F in [0, 1]: 1 where the ground course along the unit vector ``bearing`` can be held with
    margin at ``airspeed_mps`` in ``wind`` (m/s, north/east), 0 where it cannot be held at all."""
    along = wind[0] * bearing[0] + wind[1] * bearing[1]
    across = abs(wind[0] * bearing[1] - wind[1] * bearing[0])
    opposing = math.hypot(*wind) if along < 0.0 else across
    x = min(max((airspeed_mps - opposing) / FEASIBILITY_BUFFER_MPS, 0.0), 1.0)
    return math.sin(0.5 * math.pi * x) ** 2


def ground_along(airspeed_mps: float, wind: tuple[float, float], course_rad: float) -> tuple[float, float]:
    """(ground speed m/s, cos of the crab) flying the ground course ``course_rad`` at ``airspeed_mps``
    in ``wind``; where the crosswind exceeds the airspeed, the ground speed is that of the best try
    (the along-track wind) and the crab's cosine MIN_COS_CRAB."""
    t = (math.cos(course_rad), math.sin(course_rad))
    along = wind[0] * t[0] + wind[1] * t[1]
    across = wind[0] * t[1] - wind[1] * t[0]
    if airspeed_mps <= abs(across):
        return max(along, 0.0), MIN_COS_CRAB
    cos_crab = math.sqrt(1.0 - (across / airspeed_mps) ** 2)
    return max(airspeed_mps * cos_crab + along, 0.0), max(cos_crab, MIN_COS_CRAB)


def _course_reference(
    bearing: tuple[float, float], f: float, airspeed_mps: float, wind: tuple[float, float]
) -> float:
    """Ground course (rad) to ask for: the bearing's own where it is feasible (F = 1), blending toward
    the ground course of the least-drift air heading as F falls."""
    chi_b = math.atan2(bearing[1], bearing[0])
    if f >= 1.0:
        return chi_b
    w = math.hypot(*wind)
    bn, be = bearing
    along = wind[0] * bn + wind[1] * be
    across_n, across_e = wind[0] - along * bn, wind[1] - along * be
    across = math.hypot(across_n, across_e)
    # air velocity holding the bearing (where possible): cancel the crosswind, the rest along b
    fwd = math.sqrt(max(airspeed_mps**2 - across**2, 0.0))
    feas = (fwd * bn - across_n, fwd * be - across_e)
    # air velocity minimising the drift from the bearing when it cannot be held
    excess = math.sqrt(max(w * w - airspeed_mps**2, 0.0))
    drift = (excess * bn - wind[0], excess * be - wind[1])
    norm_f, norm_d = math.hypot(*feas), math.hypot(*drift)
    if norm_d < 1e-9:
        return chi_b
    vn = f * feas[0] / max(norm_f, 1e-9) + (1.0 - f) * drift[0] / norm_d
    ve = f * feas[1] / max(norm_f, 1e-9) + (1.0 - f) * drift[1] / norm_d
    norm = math.hypot(vn, ve)
    if norm < 1e-9:
        return chi_b
    gn, ge = airspeed_mps * vn / norm + wind[0], airspeed_mps * ve / norm + wind[1]
    return math.atan2(ge, gn) if math.hypot(gn, ge) > 1e-6 else chi_b


def steer(
    pp: PathPoint,
    course_ahead,
    ground_velocity: tuple[float, float],
    wind: tuple[float, float],
    airspeed_mps: float,
    gains: NpfgGains,
) -> tuple[float, float, float]:
    """(course reference rad, roll feed-forward rad, bank limit rad) for the path read at ``pp``;
    ``course_ahead(ds)`` gives the path course ``ds`` metres further along."""
    vg = math.hypot(*ground_velocity)
    bound = max(vg, MIN_BOUND_SPEED_MPS) * gains.period_s * gains.damping
    e_bar = min(abs(pp.error) / bound, 1.0)
    theta = 0.5 * math.pi * (1.0 - e_bar) ** 2
    tangent = (math.cos(pp.course), math.sin(pp.course))
    right = (-tangent[1], tangent[0])
    side = 1.0 if pp.error > 0 else -1.0
    toward = (-side * right[0], -side * right[1])
    bearing = (
        math.cos(theta) * toward[0] + math.sin(theta) * tangent[0],
        math.cos(theta) * toward[1] + math.sin(theta) * tangent[1],
    )
    f = feasibility(airspeed_mps, wind, bearing)
    course = _course_reference(bearing, f, airspeed_mps, wind)
    # the path's own lateral acceleration a moment ahead, with that point's ground speed and crab:
    # the mean curvature over ramp_s of flight centred lead_s ahead, so a step in curvature (a
    # fillet's start or end) is asked as a bank ramp that the roll loop can follow
    half = max(0.5 * vg * gains.ramp_s, 0.5)
    centre = vg * gains.lead_s
    curvature = wrap_pi(course_ahead(centre + half) - course_ahead(centre - half)) / (2.0 * half)
    vg_ahead, cos_crab_ahead = ground_along(airspeed_mps, wind, course_ahead(centre))
    proximity = math.sin(theta) ** 2
    a_path = curvature * vg_ahead**2 / cos_crab_ahead * proximity * f
    # the bearing's own course rate as the aircraft closes on the path (zero outside the bound)
    e_rate = ground_velocity[0] * right[0] + ground_velocity[1] * right[1]
    chi_rate = -math.pi * (1.0 - e_bar) * e_rate / bound if e_bar < 1.0 else 0.0
    air = (ground_velocity[0] - wind[0], ground_velocity[1] - wind[1])
    va = math.hypot(*air)
    cos_crab = (ground_velocity[0] * air[0] + ground_velocity[1] * air[1]) / max(vg * va, 1e-9)
    a_field = gains.rate_gain * vg * chi_rate / max(cos_crab, MIN_COS_CRAB)
    roll = math.atan((a_path + a_field) / G)
    # the law asks at most bank_max_rad, the plan's bank with a margin; a path whose own curvature
    # needs clearly more (an arc planned for less wind than blows) may have up to bank_hard_rad,
    # growing smoothly with the shortfall, and is flown wider beyond that
    shortfall = math.atan(abs(a_path) / G) - gains.bank_max_rad - HARD_BANK_MARGIN_RAD
    # and so may a recovery from well off the path (a quarter of the track-error bound away)
    off = min(abs(pp.error) / (0.25 * bound), 1.0) * (gains.bank_hard_rad - gains.bank_max_rad)
    limit = min(gains.bank_max_rad + max(2.0 * shortfall, off, 0.0), gains.bank_hard_rad)
    roll = min(max(roll, -limit), limit)
    # the course loop's head-room above what the path itself needs is what slowness scales down
    headroom = low_speed_bank_limit(limit, ground_along(airspeed_mps, wind, course)[0], airspeed_mps)
    return wrap_pi(course), roll, min(limit, abs(roll) + headroom)


def low_speed_bank_limit(limit_rad: float, ground_speed_mps: float, airspeed_mps: float) -> float:
    """The bank limit (rad) at ``ground_speed_mps`` below the airspeed (m/s) that turns the course no
    faster than ``limit_rad`` does in still air: atan(tan(limit) V_g / V_a), at least
    LOW_SPEED_BANK_MIN_RAD (and never more than ``limit_rad``)."""
    if ground_speed_mps >= airspeed_mps or not airspeed_mps > 0.0:
        return limit_rad
    scaled = math.atan(math.tan(limit_rad) * max(ground_speed_mps, 0.0) / airspeed_mps)
    return min(limit_rad, max(scaled, LOW_SPEED_BANK_MIN_RAD))


def orbit_point(orbit: Orbit, p: tuple[float, float]) -> PathPoint:
    """The circle's point nearest ``p``; error + right of the direction of travel."""
    dn, de = p[0] - orbit.center[0], p[1] - orbit.center[1]
    d = math.hypot(dn, de)
    phase = math.atan2(de, dn)
    lam = -1.0 if orbit.ccw else 1.0  # + clockwise: turning right, the centre on the right
    point = (
        orbit.center[0] + orbit.radius * math.cos(phase),
        orbit.center[1] + orbit.radius * math.sin(phase),
    )
    return PathPoint(
        0.0, point, wrap_pi(phase + lam * math.pi / 2.0), lam / orbit.radius, lam * (orbit.radius - d)
    )


class Npfg:
    """The law on the parameter store ``params`` (GUID_* read at every step).

    It remembers the legs it flew last: when the navigator moves on to the leg that starts where the
    last one ended, the start points of the last BEHIND_POINTS legs are kept behind it, so the
    fillet at the corner is the same path on both sides of the switch (a fillet's size depends on
    the straight run into its corner, which may pass through a lane's ends).
    """

    def __init__(self, params) -> None:
        self._params = params
        self._last: Line | None = None
        self._behind: tuple[tuple[float, float], ...] = ()

    def _points(self, line: Line) -> tuple[tuple[float, float], ...]:
        """The polyline (behind..., a, b, ahead...)."""
        last = self._last
        if last is None or line.a != last.a or line.b != last.b:
            follows = last is not None and math.dist(line.a, last.b) < 1e-6
            if follows and math.dist(last.a, line.a) > 1e-6:
                self._behind = (*self._behind, last.a)[-BEHIND_POINTS:]
            else:
                self._behind = ()
        self._last = line
        return (*self._behind, line.a, line.b, *line.ahead)

    def follow(
        self,
        path: Line | Orbit,
        p: tuple[float, float],
        speed_mps: float,
        course_rad: float,
        wind_ne: tuple[float, float] = (0.0, 0.0),
        airspeed_mps: float | None = None,
    ) -> GuidanceOutput:
        gains = gains_from_params(self._params)
        va = self._params["AIRSPEED_CRUISE"] if airspeed_mps is None else airspeed_mps
        vg = (speed_mps * math.cos(course_rad), speed_mps * math.sin(course_rad))
        if isinstance(path, Orbit):
            self._last = None
            pp = orbit_point(path, p)
            course, roll, limit = steer(pp, lambda ds: pp.course + pp.curvature * ds, vg, wind_ne, va, gains)
            dn, de = path.center[0] - p[0], path.center[1] - p[1]
            xtrack = -pp.error * (-1.0 if path.ccw else 1.0)  # + outside the circle
            return GuidanceOutput(course, roll, xtrack, abs(pp.error), math.atan2(de, dn), limit)
        dist = math.dist(path.b, p)
        bearing = math.atan2(path.b[1] - p[1], path.b[0] - p[0])
        points = self._points(path)
        if all(math.dist(q, path.a) < 1e-6 for q in points):
            return GuidanceOutput(bearing, 0.0, 0.0, dist, bearing)  # a point: fly to it
        # the leg's own stretch of the path: from the corner at a to the corner at b
        a_index = len(self._behind)
        pp = closest(points, p, (vertex_s(points, a_index), vertex_s(points, a_index + 1)))
        course, roll, limit = steer(pp, lambda ds: course_at(points, pp.s + ds), vg, wind_ne, va, gains)
        return GuidanceOutput(course, roll, pp.error, dist, bearing, limit)
