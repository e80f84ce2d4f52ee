"""From vehicle state and references to deviation coordinates and offset-free steady-state targets.

Longitudinal x = (u - u*, alpha - alpha*, theta - theta*, q, h~) with h~ = clip(altitude - h_ref, +-c):
h is a pure integrator that nothing else depends on, so measuring it from the reference is exact and
keeps the box X meaningful at any altitude. Lateral x = (v, p, r, phi). Inputs are deviations from
trim: (throttle - throttle*, elevator - elevator*), (aileron). SI units, radians, body frame FRD;
h~ in metres, positive up.

Offset-free tracking (Pannocchia & Rawlings 2003; Maeder, Borrelli & Morari 2009). The plant is
modelled per axis as the design's discrete model plus a constant state disturbance d:

    x_k = A x_{k-1} + B u_{k-1} + d,

d collecting what the linear model at the design trim does not explain at the condition flown:
trim mismatch (density, airspeed), mass and inertia offsets, a steady wind's effect. With the full
state measured, the augmented observer reduces to a filter on the one-step prediction error
e_k = x_k - (A x_{k-1} + B u_{k-1}), u_{k-1} the input actually applied (after every clip):

    d_k = d_{k-1} + L clip(e_k - d_{k-1}, +-d_limit),   d clipped to +-d_limit,

(L = ``DISTURBANCE_GAIN`` per MPC tick on the longitudinal axis, ``LATERAL_GAIN_RATIO`` L on the
lateral one). The innovation clip keeps one nonlinear transient from
throwing the estimate; the estimate only moves on ticks whose period is the model's ts_s (the
A, B of another period would predict something else). The target calculation then solves

    [[A - I, B], [C, 0]] [x_s; u_s] = [-d; r]

with C picking airspeed (linearised V = u / cos(alpha)) and h~ (lon), phi (lat): (x_s, u_s) is the
model's steady state under d, so the MPC's deviation model (x - x_s)+ = A (x - x_s) + B (u - u_s) is
exact for the constant part of the error and the output converges to r without offset. A
controller that propagates a nominal state adds d to it (z+ = A z + B v + d, :attr:`Targets.d_lon`,
:attr:`Targets.d_lat`) so the tube measures only what is not constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.artifact import Artifact, AxisDesign

#: the observer gain L (per MPC tick): a time constant of ts / L = 0.5 s at ts = 0.1 s, slow against
#: the paper's zero-mean W (its noise on d is sqrt(L / (2 - L)) ~ 1/3 of W), fast against a flight
DISTURBANCE_GAIN = 0.2
#: the lateral observer's gain as a fraction of the longitudinal one (a 2 s time constant): the roll
#: loop is the fast one, and an observer as fast as the longitudinal one adds enough phase lag that
#: under a 0.1 s board delay the roll loop rang on the lanes even after the paper's roll retune
#: (`cropwing compare --hil-delay 0.1`: lane roll RMS 6.4 deg, coverage 74 % at 1.0; 1.4 deg, 98.5 %
#: at 0.25)
LATERAL_GAIN_RATIO = 0.25
#: |d_j| and the innovation clip, as a fraction of the state box X per MPC tick. A steady 30 deg turn
#: alone needs d_alpha ~ 0.05 x_max (the level-flight model's pitch rate and load factor); a
#: constant error that moves a state by more than a fifth of its box in one tick is a transient
DISTURBANCE_LIMIT_FRACTION = 0.2
#: a tick updates the estimate only if its period is within this fraction of the model's ts_s
PERIOD_TOLERANCE = 0.25
#: fraction of the tightened h bound used as the clip of h~ (leaves room for the tube)
H_CLIP_FRACTION = 0.7
#: index of h~ in the longitudinal state
H_INDEX = 4


def _target_matrix(axis: AxisDesign, c: np.ndarray) -> np.ndarray:
    n, m = axis.bd.shape
    top = np.hstack([axis.ad - np.eye(n), axis.bd])
    bottom = np.hstack([c, np.zeros((c.shape[0], m))])
    return np.linalg.inv(np.vstack([top, bottom]))


class DisturbanceEstimator:
    """The constant state disturbance d of one axis (physical deviation units per MPC tick, the
    axis's state order), from the one-step prediction error of the design model (pure)."""

    def __init__(self, axis: AxisDesign, gain: float = DISTURBANCE_GAIN):
        if not 0.0 <= gain <= 1.0:
            raise ValueError(f"disturbance gain {gain!r} must be within 0..1")
        self.ad, self.bd, self.gain = axis.ad, axis.bd, gain
        self.limit = DISTURBANCE_LIMIT_FRACTION * axis.x_max
        self.d = np.zeros(axis.ad.shape[0])
        #: ticks at which the estimate moved
        self.updates = 0

    def reset(self) -> None:
        self.d = np.zeros_like(self.d)
        self.updates = 0

    def prediction_error(self, x_prev: np.ndarray, u_prev: np.ndarray, x: np.ndarray) -> np.ndarray:
        """e = x - (A x_prev + B u_prev): what the model without d did not predict."""
        return x - self.ad @ x_prev - self.bd @ u_prev

    def update(self, x_prev: np.ndarray, u_prev: np.ndarray, x: np.ndarray) -> np.ndarray:
        """One filter step with the previous state x_prev, the input u_prev applied since, and the
        state x now (all in the same coordinates); returns the new d."""
        innovation = np.clip(self.prediction_error(x_prev, u_prev, x) - self.d, -self.limit, self.limit)
        self.d = np.clip(self.d + self.gain * innovation, -self.limit, self.limit)
        self.updates += 1
        return self.d


@dataclass(slots=True)
class Targets:
    """Deviation states, targets, disturbance estimates and the altitude anchor for one MPC tick
    (physical units; d_lon, d_lat per MPC tick in the axis's state order)."""

    x_lon: np.ndarray
    x_lat: np.ndarray
    xs_lon: np.ndarray
    us_lon: np.ndarray
    xs_lat: np.ndarray
    us_lat: np.ndarray
    h_anchor: float
    d_lon: np.ndarray
    d_lat: np.ndarray


class Tracking:
    """Offset-free target calculation (pure: time enters as the period dt)."""

    def __init__(self, artifact: Artifact, gain: float = DISTURBANCE_GAIN):
        """``gain``: the longitudinal observer gain L, the lateral one LATERAL_GAIN_RATIO L (0 turns
        the estimator off: d stays zero)."""
        self.art = artifact
        lon, lat, trim = artifact.lon, artifact.lat, artifact.trim
        c_v = np.array(
            [[1.0 / math.cos(trim.alpha_rad), trim.airspeed_mps * math.tan(trim.alpha_rad), 0, 0, 0]]
        )
        c_h = np.array([[0, 0, 0, 0, 1.0]])
        self.c_lon = np.vstack([c_v, c_h])
        self.inv_lon = _target_matrix(lon, self.c_lon)
        self.inv_lat = _target_matrix(lat, np.array([[0, 0, 0, 1.0]]))
        self.h_clip = H_CLIP_FRACTION * float(min(lon.z_max[H_INDEX], -lon.z_min[H_INDEX]))
        self.est_lon = DisturbanceEstimator(lon, gain)
        self.est_lat = DisturbanceEstimator(lat, LATERAL_GAIN_RATIO * gain)
        self.reset()

    def reset(self) -> None:
        self.est_lon.reset()
        self.est_lat.reset()
        #: the previous tick's (x_lon, x_lat, altitude m), None before the first tick
        self._prev: tuple[np.ndarray, np.ndarray, float] | None = None

    @property
    def gain(self) -> float:
        """The longitudinal observer gain L; the lateral one is LATERAL_GAIN_RATIO L (0: no
        estimator, d stays zero)."""
        return self.est_lon.gain

    @gain.setter
    def gain(self, value: float) -> None:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"disturbance gain {value!r} must be within 0..1")
        self.est_lon.gain = float(value)
        self.est_lat.gain = LATERAL_GAIN_RATIO * float(value)

    @property
    def d_lon(self) -> np.ndarray:
        return self.est_lon.d

    @property
    def d_lat(self) -> np.ndarray:
        return self.est_lat.d

    def measure(self, s: VehicleState, altitude_ref: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(x_lon, x_lat, h_anchor): deviations, with h~ = altitude - h_anchor clipped to +-h_clip."""
        t = self.art.trim
        h_dev = min(max(s.altitude_m - altitude_ref, -self.h_clip), self.h_clip)
        x_lon = np.array(
            [s.u_mps - t.u_mps, s.alpha_rad - t.alpha_rad, s.pitch_rad - t.theta_rad, s.q_radps, h_dev]
        )
        x_lat = np.array([s.v_mps, s.p_radps, s.r_radps, s.roll_rad])
        return x_lon, x_lat, s.altitude_m - h_dev

    def applied_deviation(self, applied: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        """(u_lon, u_lat) deviations of an absolute (throttle, elevator rad, aileron rad) command."""
        t = self.art.trim
        return (
            np.array([applied[0] - t.throttle, applied[1] - t.elevator_rad]),
            np.array([applied[2] - t.aileron_rad]),
        )

    def targets(
        self,
        s: VehicleState,
        airspeed_ref: float,
        altitude_ref: float,
        roll_ref: float,
        dt: float,
        applied: tuple[float, float, float] | None = None,
    ) -> Targets:
        """One MPC tick: measure, update the disturbance estimate, solve for the targets.

        airspeed_ref (m/s), altitude_ref (m above home), roll_ref (rad); dt: the period since the
        previous tick (s). applied: the absolute (throttle, elevator rad, aileron rad) command flown
        since the previous tick, after every clip -- the u_{k-1} of the prediction error; without it
        the estimate does not move (d stays what it was).
        """
        lim = self.art.limits
        x_lon, x_lat, anchor = self.measure(s, altitude_ref)
        on_period = abs(dt - self.art.lon.ts_s) <= PERIOD_TOLERANCE * self.art.lon.ts_s
        if self._prev is not None and applied is not None and on_period:
            prev_lon, prev_lat, prev_alt = self._prev
            u_lon, u_lat = self.applied_deviation(applied)
            # the previous h~ in this tick's anchor, so the prediction error sees no anchor jump
            prev_lon = prev_lon.copy()
            prev_lon[H_INDEX] = prev_alt - anchor
            self.est_lon.update(prev_lon, u_lon, x_lon)
            self.est_lat.update(prev_lat, u_lat, x_lat)
        self._prev = (x_lon, x_lat, s.altitude_m)
        dv = airspeed_ref - self.art.trim.airspeed_mps
        phi = min(max(roll_ref, -lim.roll_limit_rad), lim.roll_limit_rad)
        xs_lon, us_lon = self._solve_lon(dv, self.est_lon.d)
        # The steady turn's sideslip, rates and aileron scale with sin(phi) (gravity's side component).
        sol = self.inv_lat @ np.concatenate([-self.est_lat.d, [math.sin(phi)]])
        sol[3] = phi
        return Targets(
            x_lon,
            x_lat,
            xs_lon,
            us_lon,
            sol[:4],
            sol[4:],
            anchor,
            self.est_lon.d.copy(),
            self.est_lat.d.copy(),
        )

    def _fits(self, xs: np.ndarray, us: np.ndarray) -> bool:
        lon = self.art.lon
        return bool(
            np.all(np.abs(xs) <= 0.9 * lon.z_max)
            and np.all(us <= 0.9 * lon.v_max)
            and np.all(us >= 0.9 * lon.v_min)
        )

    def _solve_lon(self, dv: float, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Longitudinal target for an airspeed offset dv (m/s) under the disturbance d: the reference
        part shrunk until the target fits in 0.9 Z and 0.9 V; if d alone does not fit, d shrinks too
        (the offset is then only partly removed, never the target put outside the tightened sets)."""
        rhs_d = np.concatenate([-d, [0.0, 0.0]])
        rhs_r = np.concatenate([np.zeros(5), [dv, 0.0]])
        for d_scale in (1.0, 0.5, 0.25, 0.0):
            scale = 1.0
            for _ in range(20):
                sol = self.inv_lon @ (d_scale * rhs_d + scale * rhs_r)
                if self._fits(sol[:5], sol[5:]):
                    return sol[:5], sol[5:]
                scale *= 0.8
        return np.zeros(5), np.zeros(2)
