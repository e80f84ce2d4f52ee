"""Decoupled linear models about trim by numerical (central-difference) Jacobians.

``linearize(af, airspeed=13.5, altitude=100.0, ts=0.1, gamma=0.0, turn_radius=inf, include_psi=False)
-> LinearModels``

- ``lm.lon``: states ("u", "alpha", "theta", "q", "h"), inputs ("throttle", "elevator");
- ``lm.lat``: states ("v", "p", "r", "phi") (+ "psi" with ``include_psi=True``), inputs ("aileron",).

Units: u, v in m/s (body-axis air-relative velocity components), alpha, theta, phi, psi in rad, p, q, r
in rad/s, h in m (up; x_trim holds the trim altitude), elevator/aileron in rad (Beard & McLain signs:
+delta_e trailing edge down), throttle 0..1. The models are in deviation form:
x_dot = A (x - x_trim) + B (u - u_trim); ``Ad``, ``Bd`` are their zero-order-hold discretisations at
``ts`` seconds (``None`` when ``ts`` is None). ``lm.modes`` is a modal summary: short period, phugoid,
roll, spiral, Dutch roll (eigenvalue, natural frequency rad/s, damping, time constant s where real).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from sim.airframe import Airframe
from sim.dynamics import euler_to_quat, quat_to_euler, state_derivative
from sim.trim import TrimResult, trim

LON_STATES = ("u", "alpha", "theta", "q", "h")
LON_INPUTS = ("throttle", "elevator")
LAT_STATES = ("v", "p", "r", "phi")
LAT_INPUTS = ("aileron",)


@dataclass(frozen=True)
class LinearModel:
    """x_dot = A dx + B du (continuous); x[k+1] = Ad dx[k] + Bd du[k] (ZOH at ``ts`` s)."""

    A: np.ndarray
    B: np.ndarray
    Ad: np.ndarray | None
    Bd: np.ndarray | None
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    x_trim: np.ndarray
    u_trim: np.ndarray
    ts: float | None


@dataclass(frozen=True)
class LinearModels:
    """Longitudinal and lateral models at one trim, the trim itself and the modal summary."""

    lon: LinearModel
    lat: LinearModel
    trim: TrimResult
    modes: dict


def discretize(a: np.ndarray, b: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation via the matrix exponential of [[A, B], [0, 0]] ts."""
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a
    big[:n, n:] = b
    e = expm(big * ts)
    return e[:n, :n], e[:n, n:]


def _jacobian(fun, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    cols = []
    for i, h in enumerate(steps):
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        cols.append((fun(xp) - fun(xm)) / (2.0 * h))
    return np.column_stack(cols)


def _lon_full(tr: TrimResult, xl: np.ndarray) -> np.ndarray:
    """Full 13-state from the longitudinal state (u, alpha, theta, q, h); the rest stays at trim."""
    x = tr.state.copy()
    phi, _, psi = quat_to_euler(*x[6:10])
    u, alpha, theta, q, h = xl
    x[3] = u
    x[5] = u * math.tan(alpha)
    euler_to_quat(phi, theta, psi, x[6:10])
    x[11] = q
    x[2] = -(h - tr.altitude)  # the trim state sits at p_d = 0 with the ISA density of tr.altitude
    return x


def _lat_full(tr: TrimResult, xl: np.ndarray) -> np.ndarray:
    """Full 13-state from the lateral state (v, p, r, phi[, psi])."""
    x = tr.state.copy()
    _, theta, psi = quat_to_euler(*x[6:10])
    x[4] = xl[0]
    x[10], x[12] = xl[1], xl[2]
    euler_to_quat(xl[3], theta, xl[4] if len(xl) > 4 else psi, x[6:10])
    return x


def _modes(a_lon: np.ndarray, a_lat: np.ndarray) -> dict:
    def describe(lam: complex) -> dict:
        wn = abs(lam)
        d = {
            "eigenvalue": [float(lam.real), float(abs(lam.imag))],
            "wn_radps": float(wn),
            "zeta": float(-lam.real / wn) if wn > 0 else 0.0,
        }
        if abs(lam.imag) < 1e-9 and lam.real != 0:
            d["time_constant_s"] = float(-1.0 / lam.real)
        return d

    lon = np.linalg.eigvals(a_lon)
    lon = lon[np.abs(lon) > 1e-6]  # the altitude integrator's zero
    pairs = sorted((v for v in lon if v.imag > 1e-9), key=abs)
    modes: dict = {}
    if len(pairs) == 2:
        modes["phugoid"], modes["short_period"] = describe(pairs[0]), describe(pairs[1])
    else:  # an overdamped mode splits into two reals: report them in order of magnitude
        for i, v in enumerate(sorted(lon[lon.imag >= -1e-9], key=abs)):
            modes[f"longitudinal_{i}"] = describe(v)
    lat = np.linalg.eigvals(a_lat)
    lat = lat[np.abs(lat) > 1e-6]
    reals = sorted((v for v in lat if abs(v.imag) <= 1e-9), key=abs)
    complex_ = [v for v in lat if v.imag > 1e-9]
    if complex_:
        modes["dutch_roll"] = describe(complex_[0])
    if len(reals) == 2:
        modes["spiral"], modes["roll"] = describe(reals[0]), describe(reals[1])
    else:
        for i, v in enumerate(reals):
            modes[f"lateral_{i}"] = describe(v)
    return modes


def linearize(
    af: Airframe,
    airspeed: float = 13.5,
    altitude: float = 100.0,
    ts: float | None = 0.1,
    gamma: float = 0.0,
    turn_radius: float = float("inf"),
    include_psi: bool = False,
) -> LinearModels:
    """Trim ``af`` (see :func:`sim.trim.trim`) and return its decoupled linear models (module docstring)."""
    if ts is not None and not (math.isfinite(ts) and ts > 0):
        raise ValueError(f"ts must be a positive number of seconds or None, got {ts!r}")
    tr = trim(af, airspeed=airspeed, altitude=altitude, gamma=gamma, turn_radius=turn_radius)
    prm = af.vector()

    def deriv(x, de, da, dt):
        xdot, _ = state_derivative(prm, x, de, da, dt, altitude)
        return xdot

    # longitudinal
    x_lon = np.array([tr.state[3], math.atan2(tr.state[5], tr.state[3]), tr.theta, tr.state[11], tr.altitude])
    u_lon = np.array([tr.throttle, tr.elevator])

    def f_lon(z):
        xl, ul = z[:5], z[5:]
        x = _lon_full(tr, xl)
        xd = deriv(x, ul[1], tr.aileron, ul[0])
        u, w = x[3], x[5]
        alpha_dot = (u * xd[5] - w * xd[3]) / (u * u + w * w)
        phi, theta, _ = quat_to_euler(*x[6:10])
        theta_dot = x[11] * math.cos(phi) - x[12] * math.sin(phi)
        return np.array([xd[3], alpha_dot, theta_dot, xd[11], -xd[2]])

    z0 = np.concatenate([x_lon, u_lon])
    j = _jacobian(f_lon, z0, np.array([1e-4, 1e-6, 1e-6, 1e-6, 1e-3, 1e-6, 1e-6]))
    a_lon, b_lon = j[:, :5], j[:, 5:]

    # lateral
    n_lat = 5 if include_psi else 4
    phi0, _, psi0 = quat_to_euler(*tr.state[6:10])
    x_lat = np.array([tr.state[4], tr.state[10], tr.state[12], phi0, psi0][:n_lat])
    u_lat = np.array([tr.aileron])

    def f_lat(z):
        xl, ul = z[:n_lat], z[n_lat:]
        x = _lat_full(tr, xl)
        xd = deriv(x, tr.elevator, ul[0], tr.throttle)
        phi, theta, _ = quat_to_euler(*x[6:10])
        q, r = x[11], x[12]
        phi_dot = x[10] + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta)
        out = [xd[4], xd[10], xd[12], phi_dot]
        if include_psi:
            out.append((q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta))
        return np.array(out)

    z0 = np.concatenate([x_lat, u_lat])
    j = _jacobian(f_lat, z0, np.array([1e-4, 1e-6, 1e-6, 1e-6, 1e-6][:n_lat] + [1e-6]))
    a_lat, b_lat = j[:, :n_lat], j[:, n_lat:]

    def model(a, b, states, inputs, x_trim, u_trim):
        ad, bd = discretize(a, b, ts) if ts is not None else (None, None)
        return LinearModel(
            A=a, B=b, Ad=ad, Bd=bd, states=states, inputs=inputs, x_trim=x_trim, u_trim=u_trim, ts=ts
        )

    lat_states = LAT_STATES + (("psi",) if include_psi else ())
    return LinearModels(
        lon=model(a_lon, b_lon, LON_STATES, LON_INPUTS, x_lon, u_lon),
        lat=model(a_lat, b_lat, lat_states, LAT_INPUTS, x_lat, u_lat),
        trim=tr,
        modes=_modes(a_lon, a_lat[:4, :4]),
    )
