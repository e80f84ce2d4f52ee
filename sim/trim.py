"""Trim (Beard & McLain ch. 5): the steady state for an airspeed, flight-path angle and turn radius.

``trim(af, airspeed=13.5, altitude=100.0, gamma=0.0, turn_radius=float("inf")) -> TrimResult``

airspeed in m/s (true), altitude in m AMSL (it picks the ISA density), gamma in rad (climb positive),
turn_radius in m (positive = right turn, inf = straight). Unknowns alpha, beta, phi, theta, delta_e,
delta_a, delta_t are solved by least squares so that the body accelerations and angular accelerations
vanish and h_dot = V sin(gamma), with body rates that turn at psi_dot = V cos(gamma)/R. Still air.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.constants import g
from scipy.optimize import least_squares

from sim.airframe import Airframe
from sim.dynamics import euler_to_quat, state_derivative


class TrimError(ValueError):
    """No admissible trim (surfaces or throttle out of range, or the solver did not converge)."""


@dataclass(frozen=True)
class TrimResult:
    """A trimmed flight condition. Angles rad, throttle 0..1, state = the 13-element plant state
    (position at the origin, heading north); residual = squared norm of the trim equations."""

    airspeed: float
    altitude: float
    gamma: float
    turn_radius: float
    alpha: float
    beta: float
    phi: float
    theta: float
    elevator: float
    aileron: float
    throttle: float
    elevon_right: float
    elevon_left: float
    thrust: float
    state: np.ndarray
    residual: float


def trim_state(
    airspeed: float, alpha: float, beta: float, phi: float, theta: float, psi: float, turn_rate: float
) -> np.ndarray:
    """The 13-element state flying at ``airspeed`` (still air) with these angles (rad) and a steady
    heading rate ``turn_rate`` (rad/s), at the origin."""
    x = np.zeros(13)
    x[3] = airspeed * math.cos(alpha) * math.cos(beta)
    x[4] = airspeed * math.sin(beta)
    x[5] = airspeed * math.sin(alpha) * math.cos(beta)
    euler_to_quat(phi, theta, psi, x[6:10])
    x[10] = -turn_rate * math.sin(theta)
    x[11] = turn_rate * math.sin(phi) * math.cos(theta)
    x[12] = turn_rate * math.cos(phi) * math.cos(theta)
    return x


def trim(
    af: Airframe,
    airspeed: float = 13.5,
    altitude: float = 100.0,
    gamma: float = 0.0,
    turn_radius: float = float("inf"),
) -> TrimResult:
    """Trim ``af``; see the module docstring for units. Raises :class:`TrimError` if there is none."""
    for name, value in (("airspeed", airspeed), ("altitude", altitude), ("gamma", gamma)):
        if not math.isfinite(value):
            raise TrimError(f"{name} must be finite, got {value!r}")
    if airspeed <= 1.0:
        raise TrimError(f"airspeed must be above 1 m/s, got {airspeed!r}")
    if turn_radius == 0 or math.isnan(turn_radius):
        raise TrimError(f"turn_radius must be non-zero (inf = straight), got {turn_radius!r}")
    prm = af.vector()
    omega = 0.0 if math.isinf(turn_radius) else airspeed * math.cos(gamma) / turn_radius

    def residuals(z):
        alpha, beta, phi, theta, de, da, dt = z
        x = trim_state(airspeed, alpha, beta, phi, theta, 0.0, omega)
        xdot, _ = state_derivative(prm, x, de, da, dt, altitude)
        return np.array(
            [xdot[3], xdot[4], xdot[5], xdot[10], xdot[11], xdot[12], -xdot[2] - airspeed * math.sin(gamma)]
        )

    bank_guess = math.atan(omega * airspeed / g)
    z0 = np.array([0.05, 0.0, bank_guess, 0.05 + gamma, -0.05, 0.0, 0.5])
    sol = least_squares(residuals, z0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    alpha, beta, phi, theta, de, da, dt = (float(v) for v in sol.x)
    res = float(np.sum(residuals(sol.x) ** 2))
    where = f"V={airspeed} m/s, h={altitude} m, gamma={gamma} rad, R={turn_radius} m"
    if res > 1e-10:
        raise TrimError(f"no trim for {af.name} at {where} (residual {res:.2e})")
    if not 0.0 <= dt <= 1.0:
        raise TrimError(f"no trim for {af.name} at {where}: throttle would be {dt:.3f} (outside 0..1)")
    right, left = de + da, de - da
    if max(abs(right), abs(left)) > af.surface_limit_rad:
        raise TrimError(
            f"no trim for {af.name} at {where}: elevons would be {math.degrees(right):.1f}/"
            f"{math.degrees(left):.1f} deg (limit {math.degrees(af.surface_limit_rad):.0f})"
        )
    state = trim_state(airspeed, alpha, beta, phi, theta, 0.0, omega)
    _, aux = state_derivative(prm, state, de, da, dt, altitude)
    return TrimResult(
        airspeed=float(airspeed),
        altitude=float(altitude),
        gamma=float(gamma),
        turn_radius=float(turn_radius),
        alpha=alpha,
        beta=beta,
        phi=phi,
        theta=theta,
        elevator=de,
        aileron=da,
        throttle=dt,
        elevon_right=right,
        elevon_left=left,
        thrust=float(aux[6]),
        state=state,
        residual=res,
    )
