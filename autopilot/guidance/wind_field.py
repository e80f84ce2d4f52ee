"""The ground-speed-scaled vector field: the vector field (vector_field.py) made to behave the same at
every ground speed the wind gives, with a bank-limited feed-forward.

Beard & McLain's field converges per metre of track (exp(-(2/pi) chi_inf k s)), so in time its rate
grows with the ground speed V_g and its bank demand with V_g^2: downwind it saturates the roll loop and
rings, upwind it converges slowly. Scaling the path gain by V_ref / V_g (and the orbit gain likewise)
keeps the convergence rate in time, and so the bank it asks, that of still air at the reference
airspeed V_ref (the same idea as ArduPilot's L1 length, which grows with V_g; wind-guidance.md §2-3).

The roll feed-forward of a turn is clipped to the bank the law may ask (``GUID_FF_ROLL_MAX``): a turn
that needs more (a ground-fixed arc flown downwind, tan(phi) = V_g^2 / (g R cos(beta))) is then flown
wider, and the field, on a time scale that no longer depends on V_g, brings the aircraft back onto the
path without the bank-saturated overshoot.

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2.
"""

from __future__ import annotations

import math
from dataclasses import replace

from autopilot.guidance.base import GuidanceOutput
from autopilot.guidance.paths import Line, Orbit
from autopilot.guidance.vector_field import follow_path, gains_from_params

#: the ground speed (m/s) below which the gain scale stops growing (a strong headwind)
MIN_GROUND_SPEED_MPS = 4.0
#: the widest the gain scale may go either way (-)
SCALE_LIMITS = (0.4, 2.5)


def gain_scale(ground_speed_mps: float, reference_mps: float) -> float:
    """V_ref / V_g, clipped to SCALE_LIMITS, with V_g no lower than MIN_GROUND_SPEED_MPS."""
    s = reference_mps / max(ground_speed_mps, MIN_GROUND_SPEED_MPS)
    return min(max(s, SCALE_LIMITS[0]), SCALE_LIMITS[1])


class GroundSpeedField:
    """The scaled field on the parameter store ``params`` (GUID_* and AIRSPEED_CRUISE, read at every
    step: V_ref is the cruise airspeed)."""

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
        base = gains_from_params(self._params)
        scale = gain_scale(speed_mps, self._params["AIRSPEED_CRUISE"])
        gains = replace(base, k_path=base.k_path * scale, k_orbit=base.k_orbit * scale)
        out = follow_path(path, p, speed_mps, course_rad, gains)
        cap = math.radians(self._params["GUID_FF_ROLL_MAX"])
        return replace(out, roll_ff_rad=min(max(out.roll_ff_rad, -cap), cap))
