"""Tube-based robust MPC, longitudinal and lateral, at the design's sample time (``ts_s``) inside the
board tick.

Variants (:class:`TubeVariant`; the registered ones are in registry.py):
- ``mayne``: a nominal state z runs on its own (z+ = A z + B v0*); the QP starts from z; the
  applied input is u = v0* + K (x - z). This is the fixed-nominal scheme (Rawlings, Mayne & Diehl
  3.5), not yet Mayne, Seron & Rakovic 2005 with z0 a decision variable. While x - z stays in F its
  guarantees hold; when it leaves (parametric error the additive W does not cover), z is reset to x
  and the reset is counted.
- ``chisci``: z0 = x with stage-wise tightening Z_i = X - F_i, V_i = U - K F_i (Chisci et al. 2001);
  the terminal set is not yet the robust one (A_K Z_f + A_K^N W in Z_f).
- ``paper``: the paper's Algorithm 1 as written, flaw included: z0 = x with the constant
  tightening Z, V, so K (x - z) vanishes and nothing guarantees recursive feasibility.
A failed QP is counted (``status.qp_fallbacks``) and flies the LQR law about the target on the
measured state, clipped to U; the nominal restarts from the measurement. The altitude error
the QP sees is clipped to the window from which it is feasible at trim (a rate limit on altitude
steps: the anchor follows the aircraft).

Every variant measures the same figures at every MPC tick (``status.axes``, api.AxisFigures): x - z
against the error set it claims (z the nominal prediction made at the previous tick), X and U
violations and fallbacks. Nothing is counted as contained without being compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.control.api import AxisFigures, VehicleState
from autopilot.control.artifact import Artifact, AxisDesign, mpc_axes
from autopilot.control.base import BaseController, RateGate
from autopilot.control.qp.problem import MpcProblem, QpBackend, QpData
from autopilot.control.tracking import Tracking

#: index of h~ in the longitudinal state
H_INDEX = 4
#: fraction of the QP's feasible altitude window used as the clip of h~
ALTITUDE_WINDOW_FRACTION = 0.7


@dataclass(frozen=True)
class TubeVariant:
    """How the nominal state and the tightening are chosen.

    own_nominal: the QP starts from a nominal state z that runs on its own and the ancillary law
    K (x - z) is added (Mayne); else z0 = x. stagewise_tightening: stage bounds Z_i = X - F_i,
    V_i = U - K F_i (Chisci); else the constant Z = X - F, V = U - K F.
    """

    own_nominal: bool
    stagewise_tightening: bool


MAYNE = TubeVariant(own_nominal=True, stagewise_tightening=False)
CHISCI = TubeVariant(own_nominal=False, stagewise_tightening=True)
PAPER = TubeVariant(own_nominal=False, stagewise_tightening=False)


class AxisMpc:
    """The MPC of one axis in scaled coordinates; all inputs and outputs are physical deviations."""

    def __init__(self, axis: AxisDesign, variant: TubeVariant, backend: type[QpBackend]):
        self.axis, self.variant = axis, variant
        self.dx = axis.x_max
        self.du = 0.5 * (axis.u_max - axis.u_min)
        dxm, dxi, dum = np.diag(self.dx), np.diag(1 / self.dx), np.diag(self.du)
        a_s, b_s = dxi @ axis.ad @ dxm, dxi @ axis.bd @ dum
        q_s, r_s, p_s = dxm @ axis.q @ dxm, dum @ axis.r @ dum, dxm @ axis.p @ dxm
        self.hf_s = axis.hf @ dxm
        self.prob = MpcProblem(a_s, b_s, q_s, r_s, p_s, self.hf_s, axis.horizon)
        self.backend = backend(self.prob)
        big_n = axis.horizon
        if variant.stagewise_tightening:
            f_i, kf_i = axis.stage_f_support[1 : big_n + 1], axis.stage_kf_support[:big_n]
            z_hi, z_lo = axis.x_max - f_i, -axis.x_max + f_i
            v_hi, v_lo = axis.u_max - kf_i, axis.u_min + kf_i
        else:
            z_hi, z_lo = np.tile(axis.z_max, (big_n, 1)), np.tile(axis.z_min, (big_n, 1))
            v_hi, v_lo = np.tile(axis.v_max, (big_n, 1)), np.tile(axis.v_min, (big_n, 1))
        self.z_lo, self.z_hi = z_lo / self.dx, z_hi / self.dx
        self.v_lo, self.v_hi = v_lo / self.du, v_hi / self.du
        # Terminal rows descend from [I; -I; K; -K] (Gilbert-Tan); a target (xs, us) shifts each rhs by
        # the source row evaluated at the target.
        self._src = axis.hf_source
        # The error set the variant claims for x - z at the next tick: chisci plans from z0 = x, so its
        # one-step error is w in F_1 = W; the others claim the mRPI F.
        self.tube = axis.stage_f_support[1] if variant.stagewise_tightening else axis.f_support
        self._tube = self.tube.tolist()
        self._x_max = axis.x_max.tolist()
        self._u_min, self._u_max = axis.u_min.tolist(), axis.u_max.tolist()
        self.reset()

    def reset(self) -> None:
        self.z: np.ndarray | None = None
        self.z_pred: np.ndarray | None = None
        #: the last solved plan (scaled dv, all stages), its input target and the next stage to fly
        self.figures = AxisFigures()

    def feasible_offset(self, index: int, limit: float, tol: float = 1e-3) -> float:
        """The largest |offset| <= limit (physical units) of state ``index`` from which the QP at the
        zero target is feasible for both signs (bisection, with a solver of its own so the flight
        solver's warm start is untouched)."""
        probe = type(self.backend)(self.prob)
        zero_x, zero_u = np.zeros(self.prob.n), np.zeros(self.prob.m)

        def feasible(offset: float) -> bool:
            for sign in (1.0, -1.0):
                dz0 = np.zeros(self.prob.n)
                dz0[index] = sign * offset / self.dx[index]
                data = QpData(
                    dz0,
                    zero_x,
                    zero_u,
                    self.z_lo,
                    self.z_hi,
                    self.v_lo,
                    self.v_hi,
                    self.terminal_rhs(zero_x, zero_u),
                )
                if probe.solve(data).dv0 is None:
                    return False
            return True

        if feasible(limit):
            return limit
        lo, hi = 0.0, limit
        while hi - lo > tol * limit:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
        return lo

    def terminal_rhs(self, xs: np.ndarray, us: np.ndarray) -> np.ndarray:
        """Right-hand side of the terminal set shifted to the target (xs, us) (physical deviations)."""
        # Source rows I, -I, K, -K act on z and K z; at the target they equal xs, -xs, us, -us.
        shift = np.concatenate([xs, -xs, us, -us])
        return self.axis.hf_rhs - shift[self._src]

    def control(self, x: np.ndarray, xs: np.ndarray, us: np.ndarray) -> tuple[np.ndarray, bool, float]:
        """(u, solved, solve_s): the input deviation for measured deviation x and target (xs, us)."""
        ax, fig = self.axis, self.figures
        fig.ticks += 1
        # element-wise checks on Python floats: numpy's per-call overhead dominates at n = 4..5
        xl = x.tolist()
        fig.x_violations += any(abs(a) > b for a, b in zip(xl, self._x_max, strict=True))
        outside = self.z_pred is None
        if self.z_pred is not None:
            zl = self.z_pred.tolist()
            ratio = max(abs(a - b) / f for a, b, f in zip(xl, zl, self._tube, strict=True))
            outside = ratio > 1.0 + 1e-9
            fig.tube_ticks += 1
            fig.contained += not outside
            fig.worst_tube_ratio = max(fig.worst_tube_ratio, ratio)
        if self.variant.own_nominal:
            # mayne's tube is F, the set it checks: outside it the nominal restarts at the measurement
            if outside:
                fig.resets += self.z_pred is not None
                self.z = x.copy()
            z0 = self.z
        else:
            z0 = x
        data = QpData(
            dz0=(z0 - xs) / self.dx,
            xs=xs / self.dx,
            us=us / self.du,
            z_lo=self.z_lo,
            z_hi=self.z_hi,
            v_lo=self.v_lo,
            v_hi=self.v_hi,
            hf_rhs=self.terminal_rhs(xs, us),
        )
        res = self.backend.solve(data)
        if res.dv0 is None:
            fig.fallbacks += 1
            # The LQR law about the target on the measured state, and the nominal restarts from the
            # measurement (no containment is claimed for the next tick). The shifted previous plan
            # was tried here and diverged under a board delay: its nominal drifts from the state.
            u = us + ax.k_lqr @ (x - xs)
            self.z_pred = None
            if self.variant.own_nominal:
                self.z = x.copy()
            fig.u_violations += bool(np.any(u > ax.u_max) or np.any(u < ax.u_min))
            return np.clip(u, ax.u_min, ax.u_max), False, res.solve_s
        v0 = us + res.dv0 * self.du
        self.z_pred = ax.ad @ z0 + ax.bd @ v0
        u = v0
        if self.variant.own_nominal:
            u = v0 + ax.k_tube @ (x - z0)
            self.z = self.z_pred
        ul = u.tolist()
        fig.u_violations += any(
            a > hi or a < lo for a, lo, hi in zip(ul, self._u_min, self._u_max, strict=True)
        )
        return np.clip(u, ax.u_min, ax.u_max), True, res.solve_s

    def shift_h(self, delta_m: float, h_index: int = H_INDEX) -> None:
        """Move the nominal h~ when its anchor moves by delta_m (m), so x - z keeps its meaning."""
        if self.z_pred is not None:
            self.z_pred = self.z_pred.copy()
            self.z_pred[h_index] -= delta_m
            if self.variant.own_nominal:
                self.z = self.z_pred


class TrmpcController(BaseController):
    """The TRMPC on the Controller protocol (api.py): lateral and longitudinal tube MPC."""

    name = "trmpc"

    def __init__(
        self, artifact: Artifact, variant: TubeVariant, backend: type[QpBackend], name: str = "trmpc"
    ):
        """``variant`` and ``backend`` as registered in registry.py (VARIANTS, BACKENDS); ``name`` the
        controller's label (the factory gives "trmpc-<variant>"). ArtifactError without an MPC design."""
        lon, lat = mpc_axes(artifact)
        super().__init__(artifact)
        self.variant = variant
        self.name = name
        self.tracking = Tracking(artifact)
        self.lon = AxisMpc(lon, variant, backend)
        self.lat = AxisMpc(lat, variant, backend)
        self.gate = RateGate(artifact.lon.ts_s)
        # The altitude error the QP sees stays inside the window it is feasible from at trim, with
        # room for the other states being off trim while the aircraft climbs.
        window = self.lon.feasible_offset(H_INDEX, float(min(lon.z_max[H_INDEX], -lon.z_min[H_INDEX])))
        self.tracking.h_clip = min(self.tracking.h_clip, ALTITUDE_WINDOW_FRACTION * window)
        self._reset_inner()

    def _reset_inner(self) -> None:
        self.tracking.reset()
        self.gate.reset()
        self.lon.reset()
        self.lat.reset()
        self.status.axes = {"lon": self.lon.figures, "lat": self.lat.figures}
        self._anchor: float | None = None
        trim = self.artifact.trim
        self._held = (trim.throttle, trim.elevator_rad, trim.aileron_rad)

    def _inner(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> tuple[float, float, float]:
        period = self.gate.due(state.time_s)
        if period is None:
            return self._held
        trim = self.artifact.trim
        tg = self.tracking.targets(state, airspeed_ref, altitude_ref, roll_ref, period)
        if self._anchor is not None:
            self.lon.shift_h(tg.h_anchor - self._anchor)
        self._anchor = tg.h_anchor
        u_lon, ok_lon, t_lon = self.lon.control(tg.x_lon, tg.xs_lon, tg.us_lon)
        u_lat, ok_lat, t_lat = self.lat.control(tg.x_lat, tg.xs_lat, tg.us_lat)
        self.status.qp_solves += 2
        self.status.qp_fallbacks += (not ok_lon) + (not ok_lat)
        self.status.last_solve_s = t_lon + t_lat
        self._held = (trim.throttle + u_lon[0], trim.elevator_rad + u_lon[1], trim.aileron_rad + u_lat[0])
        return self._held
