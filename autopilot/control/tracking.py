"""From vehicle state and references to deviation coordinates and steady-state targets.

Longitudinal x = (u - u*, alpha - alpha*, theta - theta*, q, h~) with h~ = clip(altitude - h_ref, +-c):
h is a pure integrator that nothing else depends on, so measuring it from the reference is exact and
keeps the box X meaningful at any altitude. Lateral x = (v, p, r, phi). Inputs are deviations from
trim: (throttle - throttle*, elevator - elevator*), (aileron). SI units, radians.

Target calculation: (x_s, u_s) solves [[A - I, B], [C, 0]] [x_s; u_s] = [0; r] with C picking
airspeed (linearised V = u / cos(alpha)) and h~ (lon), phi (lat). Slow reference integrators
(r_eff = r + d, d' = k_i (r - y)) remove the steady offset the linear model leaves on the nonlinear
plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.artifact import Artifact, AxisDesign

#: reference integrators for airspeed (m/s), altitude (m), roll (rad): rates (1/s), clamps, and the
#: error zone inside which they integrate (outside it a transient is under way and they would wind
#: up). Roll has none: the turn's feed-forward is accurate and the course PI around the roll loop
#: already integrates what is left.
INTEGRATOR_RATES = (0.4, 0.3, 0.0)
INTEGRATOR_LIMITS = (2.0, 8.0, 0.15)
INTEGRATOR_ZONES = (0.3, 1.0, 0.05)
#: fraction of the tightened h bound used as the clip of h~ (leaves room for the tube)
H_CLIP_FRACTION = 0.7


def _target_matrix(axis: AxisDesign, c: np.ndarray) -> np.ndarray:
    n, m = axis.bd.shape
    top = np.hstack([axis.ad - np.eye(n), axis.bd])
    bottom = np.hstack([c, np.zeros((c.shape[0], m))])
    return np.linalg.inv(np.vstack([top, bottom]))


@dataclass(slots=True)
class Targets:
    """Deviation states, targets and the altitude anchor for one MPC tick (physical units)."""

    x_lon: np.ndarray
    x_lat: np.ndarray
    xs_lon: np.ndarray
    us_lon: np.ndarray
    xs_lat: np.ndarray
    us_lat: np.ndarray
    h_anchor: float


class Tracking:
    """Target calculation with reference integrators (pure: time enters as dt)."""

    def __init__(self, artifact: Artifact):
        self.art = artifact
        lon, lat, trim = artifact.lon, artifact.lat, artifact.trim
        c_v = np.array(
            [[1.0 / math.cos(trim.alpha_rad), trim.airspeed_mps * math.tan(trim.alpha_rad), 0, 0, 0]]
        )
        c_h = np.array([[0, 0, 0, 0, 1.0]])
        self.c_lon = np.vstack([c_v, c_h])
        self.inv_lon = _target_matrix(lon, self.c_lon)
        self.inv_lat = _target_matrix(lat, np.array([[0, 0, 0, 1.0]]))
        self.h_clip = H_CLIP_FRACTION * float(min(lon.z_max[4], -lon.z_min[4]))
        self.d = np.zeros(3)

    def reset(self) -> None:
        self.d[:] = 0.0

    def measure(self, s: VehicleState, altitude_ref: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(x_lon, x_lat, h_anchor): deviations, with h~ = altitude - h_anchor clipped to +-h_clip."""
        t = self.art.trim
        h_dev = min(max(s.altitude_m - altitude_ref, -self.h_clip), self.h_clip)
        x_lon = np.array(
            [s.u_mps - t.u_mps, s.alpha_rad - t.alpha_rad, s.pitch_rad - t.theta_rad, s.q_radps, h_dev]
        )
        x_lat = np.array([s.v_mps, s.p_radps, s.r_radps, s.roll_rad])
        return x_lon, x_lat, s.altitude_m - h_dev

    def targets(
        self, s: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> Targets:
        """One tick: integrate the reference offsets over dt (s), measure, and solve for the targets."""
        t, lim = self.art.trim, self.art.limits
        errs = (airspeed_ref - s.airspeed_mps, altitude_ref - s.altitude_m, roll_ref - s.roll_rad)
        for i, (e, k, cap, zone) in enumerate(
            zip(errs, INTEGRATOR_RATES, INTEGRATOR_LIMITS, INTEGRATOR_ZONES, strict=True)
        ):
            if abs(e) < zone:
                self.d[i] = min(max(self.d[i] + k * e * dt, -cap), cap)
        h_ref = altitude_ref + self.d[1]
        x_lon, x_lat, anchor = self.measure(s, h_ref)
        dv = airspeed_ref + self.d[0] - t.airspeed_mps
        phi = min(max(roll_ref + self.d[2], -lim.roll_limit_rad), lim.roll_limit_rad)
        xs_lon, us_lon = self._solve_lon(dv)
        # The steady turn's sideslip, rates and aileron scale with sin(phi) (gravity's side component).
        sol = self.inv_lat @ np.array([0, 0, 0, 0, math.sin(phi)])
        sol[3] = phi
        return Targets(x_lon, x_lat, xs_lon, us_lon, sol[:4], sol[4:], anchor)

    def _solve_lon(self, dv: float) -> tuple[np.ndarray, np.ndarray]:
        """Longitudinal target for an airspeed offset dv (m/s), shrunk until it fits in 0.9 Z and 0.9 V."""
        lon = self.art.lon
        scale = 1.0
        for _ in range(20):
            sol = self.inv_lon @ np.array([0, 0, 0, 0, 0, scale * dv, 0])
            xs, us = sol[:5], sol[5:]
            if (
                np.all(np.abs(xs) <= 0.9 * lon.z_max)
                and np.all(us <= 0.9 * lon.v_max)
                and np.all(us >= 0.9 * lon.v_min)
            ):
                return xs, us
            scale *= 0.8
        return np.zeros(5), np.zeros(2)
