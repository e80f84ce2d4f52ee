"""Test helper: a guidance law flown by a kinematic aircraft in steady wind.

The aircraft holds airspeed ``va``; its heading turns at g tan(phi) / va; the roll follows the roll
reference with a first-order lag ``tau_s`` (about the mh850 design's closed roll loop); the roll
reference is the autopilot's own course PI (autopilot/control/heading.py) on the ground course, fed
the law's feed-forward and clipped to its bank limit. Positions (north, east) m, wind (north, east)
m/s where the air moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy.constants import g as G

from autopilot.control.heading import CoursePI
from autopilot.guidance.paths import Line, Orbit

#: the mh850 design's course PI gains (rad/rad, 1/s) and roll limit (rad)
KP_COURSE, KI_COURSE, ROLL_LIMIT = 1.95, 1.38, math.radians(35.0)


@dataclass
class Flown:
    """Logs per step: time (s), position, roll (rad), roll feed-forward (rad), cross-track (m), leg."""

    t: list[float] = field(default_factory=list)
    p: list[tuple[float, float]] = field(default_factory=list)
    roll: list[float] = field(default_factory=list)
    roll_ff: list[float] = field(default_factory=list)
    xtrack: list[float] = field(default_factory=list)
    leg: list[int] = field(default_factory=list)


def _passed(line: Line, p: tuple[float, float]) -> bool:
    dn, de = line.b[0] - line.a[0], line.b[1] - line.a[1]
    return (p[0] - line.b[0]) * dn + (p[1] - line.b[1]) * de > 0.0


def fly(
    law,
    waypoints: list[tuple[float, float]] | Orbit,
    start: tuple[float, float],
    heading_rad: float,
    seconds: float,
    wind: tuple[float, float] = (0.0, 0.0),
    va: float = 13.5,
    tau_s: float = 0.3,
    dt: float = 0.05,
    use_wind: bool = True,
) -> Flown:
    """Fly the legs waypoints[i] -> waypoints[i + 1] (each with the rest as ``ahead``), moving on when
    the aircraft passes the perpendicular through a leg's end, as the navigator does; or an orbit."""
    pi = CoursePI(KP_COURSE, KI_COURSE, ROLL_LIMIT)
    pn, pe = start
    psi, roll = heading_rad, 0.0
    leg = 0
    out = Flown()
    for k in range(int(round(seconds / dt))):
        vn, ve = va * math.cos(psi) + wind[0], va * math.sin(psi) + wind[1]
        if isinstance(waypoints, Orbit):
            line = waypoints
        else:
            line = Line(waypoints[leg], waypoints[leg + 1], tuple(waypoints[leg + 2 :]))
            if leg + 2 < len(waypoints) and _passed(line, (pn, pe)):
                leg += 1
                line = Line(waypoints[leg], waypoints[leg + 1], tuple(waypoints[leg + 2 :]))
        course = math.atan2(ve, vn)
        g = law.follow(line, (pn, pe), math.hypot(vn, ve), course, wind if use_wind else (0.0, 0.0), va)
        ref = pi.step(g.course_rad, course, dt, g.roll_ff_rad, g.roll_limit_rad)
        roll += (ref - roll) * dt / tau_s
        psi += G * math.tan(roll) / va * dt
        pn, pe = pn + vn * dt, pe + ve * dt
        out.t.append(k * dt)
        out.p.append((pn, pe))
        out.roll.append(roll)
        out.roll_ff.append(g.roll_ff_rad)
        out.xtrack.append(g.xtrack_m)
        out.leg.append(leg)
    return out


def arc_points(
    center: tuple[float, float], radius: float, start_rad: float, sweep_rad: float, chord_deg: float = 30.0
) -> list[tuple[float, float]]:
    """Points on a circle (angle measured from north toward east about ``center``) every ``chord_deg``
    of ``sweep_rad`` (signed: + clockwise), as the planner samples a turn."""
    n = max(1, round(abs(math.degrees(sweep_rad)) / chord_deg))
    return [
        (
            center[0] + radius * math.cos(start_rad + sweep_rad * i / n),
            center[1] + radius * math.sin(start_rad + sweep_rad * i / n),
        )
        for i in range(n + 1)
    ]
