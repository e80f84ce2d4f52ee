"""Compiled read-outs of the plant state: ground-truth numbers and noisy sensor values.

Both fill preallocated float64 arrays (indices ``T_*`` and ``S_*``) so one call replaces dozens of
interpreted operations per board tick. Units as in :class:`sim.plant.Truth` and :class:`sim.sensors.Sensors`.
"""

from __future__ import annotations

import math

from numba import njit

from sim.atmosphere import isa_density, isa_pressure, isa_temperature
from sim.dynamics import body_to_ned, ned_to_body, quat_to_euler
from sim.geo import ned_to_geodetic

(T_PHI, T_THETA, T_PSI, T_VN, T_VE, T_VD, T_COURSE, T_UR, T_VR, T_WR, T_LAT, T_LON, T_ALT, T_SIZE) = range(14)
(S_AX, S_AY, S_AZ, S_GX, S_GY, S_GZ, S_MX, S_MY, S_MZ, S_PRESS, S_DIFF, S_PALT, S_TEMP, S_SIZE) = range(14)


@njit(cache=True)
def truth_values(x, aux, frame, out):
    """Euler angles, NED ground velocity, course, air-relative body velocity and geodetic position of the
    13-state ``x`` (``aux`` from :func:`sim.dynamics.forces`; ``frame`` the home LocalFrame vector)."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    out[T_PHI], out[T_THETA], out[T_PSI] = quat_to_euler(e0, e1, e2, e3)
    vn, ve, vd = body_to_ned(e0, e1, e2, e3, x[3], x[4], x[5])
    out[T_VN], out[T_VE], out[T_VD] = vn, ve, vd
    out[T_COURSE] = math.atan2(ve, vn)
    va, alpha, beta = aux[0], aux[1], aux[2]
    out[T_UR] = va * math.cos(alpha) * math.cos(beta)
    out[T_VR] = va * math.sin(beta)
    out[T_WR] = va * math.sin(alpha) * math.cos(beta)
    out[T_LAT], out[T_LON], out[T_ALT] = ned_to_geodetic(frame, x[0], x[1], x[2])


@njit(cache=True)
def sensor_values(x, aux, alt_amsl_m, field_ned, sigma, noise, out):
    """Accelerometer (specific force), gyro, magnetometer, static/differential pressure (hPa), pressure
    altitude (m) and temperature (deg C), each with ``sigma[i] * noise[i]`` added (pressure altitude and
    temperature follow from the noisy pressure and the ISA)."""
    out[S_AX] = aux[3] + sigma[0] * noise[0]
    out[S_AY] = aux[4] + sigma[1] * noise[1]
    out[S_AZ] = aux[5] + sigma[2] * noise[2]
    out[S_GX] = x[10] + sigma[3] * noise[3]
    out[S_GY] = x[11] + sigma[4] * noise[4]
    out[S_GZ] = x[12] + sigma[5] * noise[5]
    mx, my, mz = ned_to_body(x[6], x[7], x[8], x[9], field_ned[0], field_ned[1], field_ned[2])
    out[S_MX] = mx + sigma[6] * noise[6]
    out[S_MY] = my + sigma[7] * noise[7]
    out[S_MZ] = mz + sigma[8] * noise[8]
    p_hpa = isa_pressure(alt_amsl_m) / 100.0 + sigma[9] * noise[9]
    out[S_PRESS] = p_hpa
    out[S_DIFF] = max(0.5 * isa_density(alt_amsl_m) * aux[0] * aux[0] / 100.0 + sigma[10] * noise[10], 0.0)
    out[S_PALT] = 288.15 / 0.0065 * (1.0 - (p_hpa / 1013.25) ** (1.0 / 5.25588))
    out[S_TEMP] = isa_temperature(alt_amsl_m) - 273.15
