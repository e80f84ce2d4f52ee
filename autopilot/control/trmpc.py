"""Tube-based robust MPC, longitudinal and lateral, at the design's sample time (``ts_s``) inside the
board tick.

Variants (:class:`TubeVariant`; the registered ones are in registry.py):
- ``mayne``: a nominal state z runs on its own (z+ = A z + B v0*); the QP starts from z; the
  applied input is u = v0* + K (x - z). While x - z stays in F this is Mayne et al. 2005 with its
  guarantees; when it leaves (parametric error the additive W does not cover), z is reset to x and
  the event is counted (tube containment rate).
- ``chisci``: z0 = x with stage-wise tightening Z_i = X - F_i, V_i = U - K F_i (Chisci et al. 2001).
- ``paper``: Algorithm 1 as written: z0 = x, constant tightening Z, V, so K (x - z) vanishes.
A failed QP falls back to the LQR law about the target, is counted in ``status.qp_fallbacks`` and
resets the nominal state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.artifact import Artifact, AxisDesign, mpc_axes
from autopilot.control.base import BaseController, RateGate
from autopilot.control.qp.problem import MpcProblem, QpBackend, QpData
from autopilot.control.tracking import Tracking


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


@dataclass
class TubeStats:
    """Tube bookkeeping: MPC ticks, ticks with x - z inside the box hull of F, nominal resets."""

    ticks: int = 0
    contained: int = 0
    resets: int = 0

    @property
    def containment_rate(self) -> float:
        return self.contained / self.ticks if self.ticks else 1.0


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
        self.z: np.ndarray | None = None
        self.stats = TubeStats()

    def reset(self) -> None:
        self.z = None
        self.stats = TubeStats()

    def terminal_rhs(self, xs: np.ndarray, us: np.ndarray) -> np.ndarray:
        """Right-hand side of the terminal set shifted to the target (xs, us) (physical deviations)."""
        # Source rows I, -I, K, -K act on z and K z; at the target they equal xs, -xs, us, -us.
        shift = np.concatenate([xs, -xs, us, -us])
        return self.axis.hf_rhs - shift[self._src]

    def control(self, x: np.ndarray, xs: np.ndarray, us: np.ndarray) -> tuple[np.ndarray, bool, float]:
        """(u, solved, solve_s): the input deviation for measured deviation x and target (xs, us)."""
        ax = self.axis
        self.stats.ticks += 1
        if self.variant.own_nominal:
            if self.z is None:
                self.z = x.copy()
            inside = bool(np.all(np.abs(x - self.z) <= ax.f_support + 1e-12))
            self.stats.contained += inside
            if not inside:
                self.z = x.copy()
                self.stats.resets += 1
            z0 = self.z
        else:
            z0 = x
            self.stats.contained += 1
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
            self.z = None
            u = us + ax.k_lqr @ (x - xs)
            return np.clip(u, ax.u_min, ax.u_max), False, res.solve_s
        v0 = us + res.dv0 * self.du
        if self.variant.own_nominal:
            u = v0 + ax.k_tube @ (x - z0)
            self.z = ax.ad @ z0 + ax.bd @ v0
        else:
            u = v0
        return np.clip(u, ax.u_min, ax.u_max), True, res.solve_s

    def shift_h(self, delta_m: float, h_index: int = 4) -> None:
        """Move the nominal h~ when its anchor moves by delta_m (m), so x - z keeps its meaning."""
        if self.z is not None:
            self.z[h_index] -= delta_m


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
        self._reset_inner()

    def _reset_inner(self) -> None:
        self.tracking.reset()
        self.gate.reset()
        self.lon.reset()
        self.lat.reset()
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
