"""NAV_WAYPOINT: fly the leg from where the last item was reached to the waypoint."""

from __future__ import annotations

import math

from autopilot.guidance import Line, PathTarget
from autopilot.navigator.commands.base import ACCEPTED, NavCommand, Verdict
from mavwire.dialect import mav


class Waypoint(NavCommand):
    """Reached when the aircraft passes the perpendicular through the waypoint, or comes within the
    acceptance radius (param2, else WP_RADIUS) scaled by the turn onto the next leg. ``ends_mission``:
    reaching it completes the mission (NAV_LAND, see land.py)."""

    commands = frozenset({mav.MAV_CMD_NAV_WAYPOINT})
    positional = True
    ends_mission = False

    def check(self, item):
        result = super().check(item)
        if result[0] != ACCEPTED:
            return result
        for index, (value, what) in enumerate(
            ((item.param1, "hold time"), (item.param2, "acceptance radius"), (item.param3, "pass radius")),
            start=1,
        ):
            if not math.isfinite(value):  # yaw (param4) NaN means "unchanged"; these have no such meaning
                return (
                    getattr(mav, f"MAV_MISSION_INVALID_PARAM{index}"),
                    f"item {item.seq}: {what} {value!r} is not a number",
                )
        if item.param2 < 0:
            return (
                mav.MAV_MISSION_INVALID_PARAM2,
                f"item {item.seq}: acceptance radius {item.param2:g} is negative",
            )
        return ACCEPTED, ""

    def start(self, run, nav, step):
        return run.prev_point if run.prev_point is not None else step.position  # the leg's start

    def verify(self, run, nav, leg_start, step):
        p, target_point = step.position, nav.point
        param2 = nav.item.param2
        radius = param2 if math.isfinite(param2) and param2 > 0 else step.wp_radius_m
        line = Line(leg_start, target_point, run.ahead())
        target = PathTarget(line, nav.alt_m)
        if passed(line, p) or math.dist(p, target_point) <= radius * turn_fraction(line):
            return Verdict(target, True, target_point, "end" if self.ends_mission else None)
        return Verdict(target)


def passed(line: Line, p) -> bool:
    """True once ``p`` is beyond the bisector of the corner at the line's end ``b`` (the
    perpendicular through ``b`` where the path runs straight on, or ends). Guidance rounds a corner
    on an arc tangent to both legs, which crosses the bisector at its middle but may never cross the
    perpendicular."""
    dn, de = line.b[0] - line.a[0], line.b[1] - line.a[1]
    length = math.hypot(dn, de)
    if not length:
        return False
    normal = (dn / length, de / length)
    if line.ahead:
        nn, ne = line.ahead[0][0] - line.b[0], line.ahead[0][1] - line.b[1]
        after = math.hypot(nn, ne)
        if after:
            bisector = (normal[0] + nn / after, normal[1] + ne / after)
            if math.hypot(*bisector) > 1e-6:  # a U-turn keeps the perpendicular
                normal = bisector
    return (p[0] - line.b[0]) * normal[0] + (p[1] - line.b[1]) * normal[1] > 0.0


def turn_fraction(line: Line) -> float:
    """Share of the acceptance radius that applies at ``line.b``: |turn onto the next leg| / 90 deg,
    at most 1 (as ArduPilot's L1 turn distance). A waypoint the path runs straight through (a lane's
    start or end, where the camera switches) is reached where the aircraft passes it, not up to a
    radius early; the full radius applies where the path turns sharply or ends."""
    if not line.ahead:
        return 1.0
    leg = math.atan2(line.b[1] - line.a[1], line.b[0] - line.a[0])
    nxt = math.atan2(line.ahead[0][1] - line.b[1], line.ahead[0][0] - line.b[0])
    turn = abs((nxt - leg + math.pi) % (2.0 * math.pi) - math.pi)
    return min(1.0, turn / (math.pi / 2.0))
