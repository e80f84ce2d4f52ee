"""Elevon mixing (Beard & McLain): delta_e = (R + L) / 2, delta_a = (R - L) / 2.

All angles in radians, positive trailing edge down. Each surface saturates at +-SURFACE_LIMIT_RAD;
mixing clips after combining because that is where the physical limit lives.
"""

from __future__ import annotations

import math

#: physical travel of each elevon (rad), the airframe's ``surface_limit_deg``; a different fact from
#: the HIL channel scaling ``mavwire.hil.SURFACE_FULL_SCALE_RAD``, which happens to have the same value
SURFACE_LIMIT_RAD = math.radians(25.0)


def mix(elevator_rad: float, aileron_rad: float) -> tuple[float, float]:
    """Virtual elevator/aileron (rad) -> (right, left) elevon deflections (rad), each clipped to travel."""
    right = elevator_rad + aileron_rad
    left = elevator_rad - aileron_rad
    return clip_surface(right), clip_surface(left)


def mix_unclipped(elevator_rad: float, aileron_rad: float) -> tuple[float, float]:
    """(right, left) demand before saturation (rad); used to count surface-limit violations."""
    return elevator_rad + aileron_rad, elevator_rad - aileron_rad


def unmix(right_rad: float, left_rad: float) -> tuple[float, float]:
    """(right, left) elevon deflections (rad) -> (elevator, aileron) (rad)."""
    return 0.5 * (right_rad + left_rad), 0.5 * (right_rad - left_rad)


def clip_surface(delta_rad: float) -> float:
    """Clip one surface deflection to +-SURFACE_LIMIT_RAD (conditional expressions: min/max calls
    cost more than the comparison, twice per board tick)."""
    if delta_rad > SURFACE_LIMIT_RAD:
        return SURFACE_LIMIT_RAD
    return -SURFACE_LIMIT_RAD if delta_rad < -SURFACE_LIMIT_RAD else delta_rad
