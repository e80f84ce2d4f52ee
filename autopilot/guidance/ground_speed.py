"""A floor on the ground speed: the airspeed reference raised in a head wind (pure).

Near zero ground speed the aircraft no longer steers its ground course: a gust of the ground speed's
size turns the course through 90 deg or more, and a loop closing on it banks back and forth or turns
the aircraft downwind through a full loop (measured: 50 m off a lane, 8 m/s from 45 deg in moderate
turbulence, the ground speed 0.2-3 m/s for 20 s against the 6.6 m/s the mean wind gives). As PX4's
fixed-wing position control does with its minimum ground speed, the airspeed reference is raised
until the ground speed the estimated wind gives along the course reference reaches GUID_GSPD_MIN,
no higher than AIRSPEED_MAX. The vehicle takes the last tick's course reference and hands the raised
airspeed to the guidance law, whose bearing feasibility must see the airspeed flown: with the cruise
airspeed it turned the course downwind as the wind neared it, which dropped the floor.
"""

from __future__ import annotations

import math


def airspeed_for_ground_speed(
    airspeed_mps: float,
    course_rad: float,
    wind_ne: tuple[float, float],
    ground_speed_min_mps: float,
    airspeed_max_mps: float,
) -> float:
    """The airspeed reference (m/s): ``airspeed_mps`` or, where that leaves the ground speed along
    ``course_rad`` (rad, north = 0, east = +pi/2) in ``wind_ne`` (north, east m/s, where the air
    moves) below ``ground_speed_min_mps``, the airspeed that reaches it, sqrt((V_g,min - w_along)^2 +
    w_across^2); never above ``airspeed_max_mps``, never below ``airspeed_mps``."""
    if not ground_speed_min_mps > 0.0:
        return airspeed_mps
    along = wind_ne[0] * math.cos(course_rad) + wind_ne[1] * math.sin(course_rad)
    across = -wind_ne[0] * math.sin(course_rad) + wind_ne[1] * math.cos(course_rad)
    needed = math.hypot(ground_speed_min_mps - along, across)
    return min(max(airspeed_mps, needed), max(airspeed_mps, airspeed_max_mps))
