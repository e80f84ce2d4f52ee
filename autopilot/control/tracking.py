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

    d_k = d_{k-1} + L_k clip(e_k - d_{k-1}, +-d_limit),   d clipped to +-d_limit,

(L = ``DISTURBANCE_GAIN`` per MPC tick on the longitudinal axis, ``LATERAL_GAIN_RATIO`` L on the
lateral one; L_k = max(L, 1 / k) at the k-th update, :func:`effective_gain`: the running mean of the
errors until it is as slow as L, the gain of a filter on a constant started from no prior, so an
offset present from the first tick is estimated in a few ticks instead of 1 / L: at the start of a
run with +-10 % spread it was up to 0.038 rad/s of one-step error on q, benchmarks/tube_residual.py).
The innovation clip keeps one nonlinear transient from
throwing the estimate; the estimate only moves on ticks whose period is the model's ts_s (the
A, B of another period would predict something else). The target calculation then solves

    [[A - I, B], [C, 0]] [x_s; u_s] = [-d; r]

with C picking airspeed (linearised V = u / cos(alpha)) and h~ (lon), phi (lat): (x_s, u_s) is the
model's steady state under d, so the MPC's deviation model (x - x_s)+ = A (x - x_s) + B (u - u_s) is
exact for the constant part of the error and the output converges to r without offset. A
controller that propagates a nominal state adds d to it (z+ = A z + B v + d, :attr:`Targets.d_lon`,
:attr:`Targets.d_lat`) so the tube measures only what is not constant.

Every target handed to the QP is admissible for its terminal set: the longitudinal one is shrunk
into 0.9 Z x 0.9 V (``_solve_lon``, inside the design's Theta_lon), the lateral one clamped into the
design's Theta_lat (``_solve_lat``: a roll beyond Theta_lat's bound, 33.5 deg on the shipped mh850
design, or an estimate that pushes the steady turn out of 0.99 Z x 0.99 V, is cut back).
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
#: index of phi in the lateral state
PHI_INDEX = 3
#: resolution (rad) of the roll a lateral target is clamped to when the estimate d makes a row of
#: Theta_lat other than the roll bound bind (``Tracking._solve_lat``)
ROLL_CLAMP_TOL_RAD = 1e-4


def _target_matrix(axis: AxisDesign, c: np.ndarray) -> np.ndarray:
    n, m = axis.bd.shape
    top = np.hstack([axis.ad - np.eye(n), axis.bd])
    bottom = np.hstack([c, np.zeros((c.shape[0], m))])
    return np.linalg.inv(np.vstack([top, bottom]))


def effective_gain(gain: float, updates: int) -> float:
    """The gain of the (updates + 1)-th update: max(gain, 1 / (updates + 1)), 0 if the estimator is
    off (gain 0)."""
    if gain == 0.0:
        return 0.0
    return max(gain, 1.0 / (updates + 1))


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
        gain = effective_gain(self.gain, self.updates)
        self.d = np.clip(self.d + gain * innovation, -self.limit, self.limit)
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
        # the 0.9 Z x 0.9 V box of the longitudinal targets as Python floats (``_fits``)
        self._fit_x = (0.9 * lon.z_max).tolist()
        self._fit_u = list(zip((0.9 * lon.v_min).tolist(), (0.9 * lon.v_max).tolist(), strict=True))
        self._theta_lat = _roll_bounds(lat)
        # One tick's arithmetic as two products on stacked vectors (numpy's per-call overhead, not
        # the arithmetic, is the cost at n = 4..5): the prediction errors of both axes from
        # [x_lon; x_lat; x_prev_lon; x_prev_lat; u_lon; u_lat], and both axes' unclamped targets
        # (``_solve_lon``'s first candidate, ``lateral_target``) with Theta_lat's margins.
        n_lon, n_lat = lon.ad.shape[0], lat.ad.shape[0]
        n_x = n_lon + n_lat
        blocks = np.zeros((n_x, 2 * n_x + lon.bd.shape[1] + lat.bd.shape[1]))
        blocks[:, :n_x] = np.eye(n_x)
        blocks[:n_lon, n_x : n_x + n_lon] = -lon.ad
        blocks[n_lon:n_x, n_x + n_lon : 2 * n_x] = -lat.ad
        blocks[:n_lon, 2 * n_x : 2 * n_x + lon.bd.shape[1]] = -lon.bd
        blocks[n_lon:n_x, 2 * n_x + lon.bd.shape[1] :] = -lat.bd
        self._prediction = blocks
        # Rows [x_s; u_s] (lon), [x_s; u_s] (lat) and, with Theta_lat, its margins target_rhs -
        # target_rows [x_s; u_s] (lat), of v = [d_lon; d_lat; dv; sin phi; phi - sin phi; 1]; the
        # lateral target's phi entry is sin phi + (phi - sin phi) = phi.
        n_t, n_l = self.inv_lon.shape[0], self.inv_lat.shape[0]
        lat_rows = np.zeros((n_l, n_x + 4))
        lat_rows[:, n_lon:n_x] = -self.inv_lat[:, :n_lat]
        lat_rows[:, n_x + 1] = self.inv_lat[:, n_lat]
        lat_rows[PHI_INDEX, n_x + 2] = 1.0
        blocks = [np.zeros((n_t, n_x + 4)), lat_rows]
        blocks[0][:, :n_lon] = -self.inv_lon[:, :n_lon]
        blocks[0][:, n_x] = self.inv_lon[:, n_lon]
        if self._theta_lat is not None:
            margins = -self._theta_lat[0] @ lat_rows
            margins[:, n_x + 3] += self._theta_lat[1]
            blocks.append(margins)
        self._targets_of = np.ascontiguousarray(np.vstack(blocks))
        self._n_targets = (n_t, n_t + n_l)
        self._estimator_key: tuple | None = None
        self.reset()

    def reset(self) -> None:
        self.est_lon.reset()
        self.est_lat.reset()
        #: the previous tick's altitude (m), None before the first tick, and its [x_lon; x_lat]
        self._prev_altitude: float | None = None
        self._prev_values: list[float] = []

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
        values, anchor = self._deviations(s, altitude_ref)
        return np.array(values[:5]), np.array(values[5:]), anchor

    def _deviations(self, s: VehicleState, altitude_ref: float) -> tuple[list[float], float]:
        """([x_lon; x_lat] as Python floats, h_anchor) of :meth:`measure` (a list: the tick works on
        floats, numpy's per-call overhead dominating at n = 4..5)."""
        t = self.art.trim
        h_dev = min(max(s.altitude_m - altitude_ref, -self.h_clip), self.h_clip)
        values = [
            s.u_mps - t.u_mps,
            s.alpha_rad - t.alpha_rad,
            s.pitch_rad - t.theta_rad,
            s.q_radps,
            h_dev,
            s.v_mps,
            s.p_radps,
            s.r_radps,
            s.roll_rad,
        ]
        return values, s.altitude_m - h_dev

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
        t, lon = self.art.trim, self.art.lon
        values, anchor = self._deviations(s, altitude_ref)
        x_all = np.array(values)
        x_lon, x_lat = x_all[:5], x_all[5:]
        on_period = abs(dt - lon.ts_s) <= PERIOD_TOLERANCE * lon.ts_s
        if self._prev_altitude is not None and applied is not None and on_period:
            # [x; x_prev; u_prev] with the previous h~ in this tick's anchor (no anchor jump in the
            # prediction error) and the applied input as deviations (applied_deviation)
            stacked = values + self._prev_values
            stacked[len(values) + H_INDEX] = self._prev_altitude - anchor
            stacked += (applied[0] - t.throttle, applied[1] - t.elevator_rad, applied[2] - t.aileron_rad)
            self._update_estimates((self._prediction @ np.array(stacked)).tolist())
        self._prev_altitude, self._prev_values = s.altitude_m, values
        roll_limit = self.art.limits.roll_limit_rad
        phi = min(max(roll_ref, -roll_limit), roll_limit)
        if self._theta_lat is not None:  # Theta_lat's roll bound (``_solve_lat``)
            phi = min(max(phi, self._theta_lat[2]), self._theta_lat[3])
        dv = airspeed_ref - t.airspeed_mps
        d_lon, d_lat = self.est_lon.d, self.est_lat.d
        sin_phi = math.sin(phi)
        both = self._targets_of @ np.concatenate((d_lon, d_lat, (dv, sin_phi, phi - sin_phi, 1.0)))
        n_t, n_tl = self._n_targets
        xs_lon, us_lon = both[:5], both[5:n_t]
        if not self._fits_values(both[:n_t].tolist()):
            xs_lon, us_lon = self._solve_lon(dv, d_lon)
        if self._theta_lat is not None and both[n_tl:].min() < 0.0:
            xs_lat, us_lat = self._solve_lat(phi, d_lat)
        else:
            xs_lat, us_lat = both[n_t : n_t + PHI_INDEX + 1], both[n_t + PHI_INDEX + 1 : n_tl]
        # est_*.d is replaced at every update, never written in place: the Targets may share it
        return Targets(x_lon, x_lat, xs_lon, us_lon, xs_lat, us_lat, anchor, d_lon, d_lat)

    def _update_estimates(self, errors: list[float]) -> None:
        """DisturbanceEstimator.update of both axes at once, from their stacked prediction errors
        [e_lon; e_lat]: the same clip, gain and clip, on Python floats (9 of them: cheaper than the
        eight numpy calls of the vector form; conditional expressions, not min/max calls)."""
        lon, lat = self.est_lon, self.est_lat
        g_lon, g_lat = effective_gain(lon.gain, lon.updates), effective_gain(lat.gain, lat.updates)
        key = (g_lon, g_lat, lon.limit, lat.limit)
        cached = self._estimator_key
        if cached is None or not (
            key[0] == cached[0] and key[1] == cached[1] and key[2] is cached[2] and key[3] is cached[3]
        ):
            limits = lon.limit.tolist() + lat.limit.tolist()
            gains = [g_lon] * len(lon.limit) + [g_lat] * len(lat.limit)
            self._estimator_key, self._estimator_values = key, list(zip(limits, gains, strict=True))
        new = []
        for e, d, (lim, g) in zip(
            errors, lon.d.tolist() + lat.d.tolist(), self._estimator_values, strict=True
        ):
            innovation = e - d
            innovation = lim if innovation > lim else (-lim if innovation < -lim else innovation)
            d = d + g * innovation
            new.append(lim if d > lim else (-lim if d < -lim else d))
        d_all = np.array(new)
        n_lon = len(lon.d)
        lon.d, lat.d = d_all[:n_lon], d_all[n_lon:]
        lon.updates += 1
        lat.updates += 1

    def _fits(self, xs: np.ndarray, us: np.ndarray) -> bool:
        return self._fits_values(xs.tolist() + us.tolist())

    def _fits_values(self, target: list[float]) -> bool:
        """The longitudinal target [x_s; u_s] inside 0.9 Z x 0.9 V (Python floats: 7 comparisons)."""
        n = len(self._fit_x)
        for a, b in zip(target[:n], self._fit_x, strict=True):
            if not -b <= a <= b:
                return False
        for a, (lo, hi) in zip(target[n:], self._fit_u, strict=True):
            if not lo <= a <= hi:
                return False
        return True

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

    def lateral_target(self, phi: float, d: np.ndarray) -> np.ndarray:
        """[x_s; u_s] of the steady turn at roll phi (rad) under the disturbance d, unclamped: the
        sideslip, rates and aileron scale with sin(phi) (gravity's side component); phi itself is
        the target's roll."""
        sol = self.inv_lat @ np.concatenate([-d, [math.sin(phi)]])
        sol[PHI_INDEX] = phi
        return sol

    def _solve_lat(self, phi: float, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lateral target for roll phi (rad) under d, clamped into the design's Theta_lat
        (``target_rows``, ``target_rhs``; design/terminal.py), the targets its terminal set holds:
        phi first clipped to Theta's roll bound; if d makes another row bind, the largest roll
        toward phi that fits (bisection to ROLL_CLAMP_TOL_RAD: every row is affine in (sin phi,
        phi), nearly linear in phi on |phi| < 0.6 rad); if d alone does not fit, d shrinks as in
        ``_solve_lon``. The zero target is in Theta, so the clamp always ends inside it. Without
        Theta (an old artifact) only the roll reference limit applies."""
        n = PHI_INDEX + 1
        if self._theta_lat is None:
            sol = self.lateral_target(phi, d)
            return sol[:n], sol[n:]
        rows, rhs, phi_lo, phi_hi = self._theta_lat
        phi = min(max(phi, phi_lo), phi_hi)

        def inside(t: np.ndarray) -> bool:
            return bool(np.all(rows @ t <= rhs))

        sol = self.lateral_target(phi, d)
        if not inside(sol):
            for d_scale in (1.0, 0.5, 0.25, 0.0):
                d_used = d_scale * d
                if inside(self.lateral_target(0.0, d_used)):
                    break
            sol = self.lateral_target(phi, d_used)
            if not inside(sol):
                lo, hi = 0.0, phi  # lo: a roll that fits; hi: one that does not
                sol = self.lateral_target(lo, d_used)
                while abs(hi - lo) > ROLL_CLAMP_TOL_RAD:
                    mid = 0.5 * (lo + hi)
                    trial = self.lateral_target(mid, d_used)
                    if inside(trial):
                        lo, sol = mid, trial
                    else:
                        hi = mid
        return sol[:n], sol[n:]


def _roll_bounds(lat: AxisDesign) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """(rows, rhs, phi_lo, phi_hi) of the design's Theta_lat, phi_lo..phi_hi the roll interval its
    rows on phi alone allow (rad); None for a design without Theta."""
    rows, rhs = getattr(lat, "target_rows", None), getattr(lat, "target_rhs", None)
    if rows is None or rhs is None:
        return None
    rows, rhs = np.asarray(rows, float), np.asarray(rhs, float)
    others = np.delete(rows, PHI_INDEX, axis=1)
    on_phi = np.all(others == 0.0, axis=1) & (rows[:, PHI_INDEX] != 0.0)
    coef, bound = rows[on_phi, PHI_INDEX], rhs[on_phi]
    phi_hi = float(np.min(bound[coef > 0] / coef[coef > 0], initial=math.inf))
    phi_lo = float(np.max(bound[coef < 0] / coef[coef < 0], initial=-math.inf))
    return rows, rhs, phi_lo, phi_hi
