"""Tube-based robust MPC, longitudinal and lateral, at the design's sample time (``ts_s``) inside the
board tick.

Variants (:class:`TubeVariant`; the registered ones are in registry.py):
- ``mayne``: Mayne, Seron & Rakovic 2005. The initial nominal state z0 is a decision variable of
  the QP with x - z0 in F (outer-bounded by its box hull ``f_support``, the design's H-representation
  ``f_rows``, ``f_rhs`` of an RPI outer set when the artifact has one, and |K (x - z0)| <= h_KF, so
  the ancillary law stays in the margin U - V left for it); the cost is on the
  nominal trajectory from z0, and the applied input is u = v0* + K (x - z0*). z0 = x always meets
  x - z0 in F, so that constraint is hard and nothing is ever reset.
- ``chisci``: z0 = x with stage-wise tightening Z_i = X - F_i, V_i = U - K F_i (Chisci et al. 2001)
  and the design's robust terminal set (A_t Z_f + A_K^N W in Z_f, for every admissible target).
- ``paper``: the paper's Algorithm 1 as written, flaw included: z0 = x with the constant
  tightening Z, V, so K (x - z) vanishes and nothing guarantees recursive feasibility.

Every variant's state and terminal constraints are soft with an exact penalty (qp/problem.py): the
QP is feasible from any measured state and, whenever the hard QP is feasible, returns its solution
with zero slack. Inputs stay hard (U is physical). A tick whose plan needs slack at any stage (the
hard QP was infeasible) is counted (``soft_ticks``) and flies the design's LQR law
u_s + K_lqr (x - x_s), clipped to U, instead of the soft plan; every plan
starts from the measured state projected onto Z (the figures compare x itself). A QP that still
fails (a solver failure) is counted (``status.qp_fallbacks``) and flies the shifted previous plan
with the tube law, u = v_j + K (x - z_j), clipped to U, and after the plan's last stage the
terminal law on the plan's nominal: a fallback moves no further than the plan it continues. The
altitude error the QP sees is clipped to the window from which the hard QP is feasible at trim (a
rate limit on altitude steps: the anchor follows the aircraft).

Every variant measures the same figures at every MPC tick (``status.axes``, api.AxisFigures): x - z
against the error set it claims (z the nominal prediction made at the previous tick), X and U
violations, soft ticks and fallbacks. Nothing is counted as contained without being compared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.api import AxisFigures, VehicleState
from autopilot.control.artifact import Artifact, AxisDesign, mpc_axes
from autopilot.control.base import BaseController, RateGate
from autopilot.control.qp.problem import SLACK_TOL, MpcProblem, QpBackend, QpData
from autopilot.control.shaping import ReferenceRamp
from autopilot.control.tracking import Tracking

#: index of h~ in the longitudinal state
H_INDEX = 4
#: fraction of the QP's feasible altitude window used as the clip of h~
ALTITUDE_WINDOW_FRACTION = 0.7
#: an input this far (rad, throttle fraction) past U counts as on it: mayne's plan may put v0 on
#: V's bound and K (x - z0) on its margin h_KF, whose sum is U's bound up to rounding
U_ROUNDING = 1e-9
#: mayne's cost on the nominal's offset from the measured state, (z0 - x)' W0 (z0 - x) with
#: W0 = INITIAL_STATE_WEIGHT x P (scaled): the tube sized for the measured model error is wide (phi
#: +-0.15 rad), and with the nominal cost alone the QP parks z0 on the target and leaves x - z0 to
#: the weak tube gain (lane cross-track RMS 0.45 m instead of 0.04 m); with it the nominal follows x
#: unless a constraint needs it elsewhere in the tube, and x - z0 in F stays a hard constraint. Only
#: for a design with the measured W: the paper's thin tube leaves z0 no room to park
INITIAL_STATE_WEIGHT = 10.0


@dataclass(frozen=True)
class TubeVariant:
    """How the nominal state and the tightening are chosen.

    own_nominal: the initial nominal state z0 is a decision of the QP with x - z0 in F and the
    ancillary law K (x - z0) is added (Mayne, Seron & Rakovic 2005); else z0 = x.
    stagewise_tightening: stage bounds Z_i = X - F_i, V_i = U - K F_i (Chisci); else the constant
    Z = X - F, V = U - K F.
    """

    own_nominal: bool
    stagewise_tightening: bool


MAYNE = TubeVariant(own_nominal=True, stagewise_tightening=False)
CHISCI = TubeVariant(own_nominal=False, stagewise_tightening=True)
PAPER = TubeVariant(own_nominal=False, stagewise_tightening=False)


def tube_rows(axis: AxisDesign) -> tuple[np.ndarray, np.ndarray]:
    """(D, h) of an outer set {e : D e <= h} of the tube F (physical units) beyond its box hull: the
    design's H-representation ``f_rows``, ``f_rhs`` of an RPI outer set when the artifact has one,
    and always |K_tube e| <= h_KF (``kf_support``), so the ancillary law K (x - z0) stays in the
    input margin U - V the tightening left for it (the box hull alone would let it out)."""
    k = np.asarray(axis.k_tube, float)
    rows, rhs = [k, -k], [axis.kf_support, axis.kf_support]
    f_rows, f_rhs = getattr(axis, "f_rows", None), getattr(axis, "f_rhs", None)
    if f_rows is not None and f_rhs is not None:
        rows.insert(0, np.asarray(f_rows, float))
        rhs.insert(0, np.asarray(f_rhs, float))
    return np.vstack(rows), np.concatenate(rhs)


class AxisMpc:
    """The MPC of one axis in scaled coordinates; all inputs and outputs are physical deviations."""

    def __init__(
        self, axis: AxisDesign, variant: TubeVariant, backend: type[QpBackend], initial_weight: float = 0.0
    ):
        """``initial_weight``: c of the cost c (z0 - x)' P (z0 - x) of a variant with its own nominal
        (0: none; the controller gives INITIAL_STATE_WEIGHT to a design with the measured W)."""
        self.axis, self.variant = axis, variant
        self.dx = axis.x_max
        self.du = 0.5 * (axis.u_max - axis.u_min)
        dxm, dxi, dum = np.diag(self.dx), np.diag(1 / self.dx), np.diag(self.du)
        a_s, b_s = dxi @ axis.ad @ dxm, dxi @ axis.bd @ dum
        q_s, r_s, p_s = dxm @ axis.q @ dxm, dum @ axis.r @ dum, dxm @ axis.p @ dxm
        # chisci's robust terminal set (A_t Z_f + A_K^N W in Z_f) where the design has one; every set
        # holds for all targets in the design's Theta: hf dz + hf_target [xs; us] <= hf_rhs
        if variant.stagewise_tightening and axis.hf_chisci is not None:
            hf, self._hf_target, self._hf_rhs = axis.hf_chisci, axis.hf_chisci_target, axis.hf_chisci_rhs
        else:
            hf, self._hf_target, self._hf_rhs = axis.hf, axis.hf_target, axis.hf_rhs
        self.hf_s = hf @ dxm
        rows = tube_rows(axis) if variant.own_nominal else None
        self.prob = MpcProblem(
            a_s,
            b_s,
            q_s,
            r_s,
            p_s,
            self.hf_s,
            axis.horizon,
            free_initial=variant.own_nominal,
            tube_box=axis.f_support / self.dx,
            tube_rows=None if rows is None else (rows[0] @ dxm, rows[1]),
            initial_weight=initial_weight * p_s if variant.own_nominal and initial_weight > 0 else None,
        )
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
        #: the box the measured state is projected onto before planning (physical): Z = X - F
        z_lo_m, z_hi_m = np.asarray(axis.z_min, float).tolist(), np.asarray(axis.z_max, float).tolist()
        self._plan_box = list(zip(z_lo_m, z_hi_m, strict=True))
        self._u_lo, self._u_hi = np.asarray(axis.u_min, float), np.asarray(axis.u_max, float)
        self.v_lo, self.v_hi = v_lo / self.du, v_hi / self.du
        # The error set the variant claims for x - z at the next tick: chisci plans from z0 = x, so its
        # one-step error is w in F_1 = W; the others claim the mRPI F.
        self.tube = axis.stage_f_support[1] if variant.stagewise_tightening else axis.f_support
        self._tube = self.tube.tolist()
        self._x_max = axis.x_max.tolist()
        self._u_min, self._u_max = axis.u_min.tolist(), axis.u_max.tolist()
        self._build_tick_map()
        self.reset()

    def _build_tick_map(self) -> None:
        """One tick as two affine maps, built once from the reference formulas (``_data``,
        ``MpcProblem.condensed``, ``_apply``) at zero and the unit vectors (they are affine, so this
        is exact to rounding): of w = [x; xs; us] (physical deviations), the QpData fields, the
        condensed (f, lower, upper) and the w-part of (u, z+); of the solution y, the rest of
        (u, z+). A tick then costs two matrix-vector products instead of some thirty numpy calls on
        vectors of 1..5 entries, whose per-call overhead was most of the tick."""
        n, m = self.prob.n, self.prob.m
        width = 2 * n + m

        def stacked_w(w: np.ndarray) -> np.ndarray:
            x, xs, us = w[:n], w[n : 2 * n], w[2 * n :]
            data = self._data(x, xs, us)
            u, z_next = self._apply(x, xs, us, data, np.zeros(self.prob.n_vars))
            fields = (data.dz0, data.xs, data.us, data.hf_rhs)
            return np.concatenate([*fields, *self.prob.condensed(data), u, z_next])

        q0 = stacked_w(np.zeros(width))
        q_of_w = np.column_stack([stacked_w(e) - q0 for e in np.eye(width)])
        sizes = [n, n, m, self.prob.n_terminal, self.prob.n_vars]
        sizes += [self.prob.n_vars + self.prob.n_general] * 2 + [m + n]
        ends = np.cumsum(sizes).tolist()
        self._q_slices = [slice(a, b) for a, b in zip([0, *ends[:-1]], ends, strict=True)]
        self._q0, self._q_of_w = q0, np.ascontiguousarray(q_of_w)
        zero = np.zeros(n)
        data0 = self._data(zero, zero, np.zeros(m))
        u0, z0 = self._apply(zero, zero, np.zeros(m), data0, np.zeros(self.prob.n_vars))
        base = np.concatenate([u0, z0])
        self._post_of_y = np.column_stack(
            [
                np.concatenate(self._apply(zero, zero, np.zeros(m), data0, e)) - base
                for e in np.eye(self.prob.n_vars)
            ]
        )

    def _apply(
        self, x: np.ndarray, xs: np.ndarray, us: np.ndarray, data: QpData, y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(u, z+) of the solution y (the reference formula of the tick map): u = v0 + K (x - z0*)
        with a free initial state (u = v0 with z0 = x otherwise), z+ = A z0 + B v0 without d."""
        ax = self.axis
        v0 = us + y[: self.prob.m] * self.du
        if self.variant.own_nominal:
            z0 = xs + self.prob.initial_state(data, y) * self.dx
            u = v0 + ax.k_tube @ (x - z0)
        else:
            z0, u = x, v0
        return u, ax.ad @ z0 + ax.bd @ v0

    def reset(self) -> None:
        #: the nominal state predicted for the next tick (physical deviation), None if none is claimed
        self.z_pred: np.ndarray | None = None
        #: the last solved plan (QpData, solution y, target xs, us) and the stage the next tick flies
        self._plan: tuple[QpData, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._plan_z: np.ndarray | None = None
        self._plan_v: np.ndarray | None = None
        self._plan_stage = 0
        self._plan_h_shift = 0.0
        self.figures = AxisFigures(bound=tuple(self._tube))

    def _data(self, x: np.ndarray, xs: np.ndarray, us: np.ndarray) -> QpData:
        return QpData(
            dz0=(x - xs) / self.dx,
            xs=xs / self.dx,
            us=us / self.du,
            z_lo=self.z_lo,
            z_hi=self.z_hi,
            v_lo=self.v_lo,
            v_hi=self.v_hi,
            hf_rhs=self.terminal_rhs(xs, us),
        )

    def feasible_offset(self, index: int, limit: float, tol: float = 1e-3) -> float:
        """The largest |offset| <= limit (physical units) of state ``index`` from which the hard QP
        at the zero target is feasible for both signs: the soft QP needs no slack (bisection, with a
        solver of its own so the flight solver's warm start is untouched)."""
        probe = type(self.backend)(self.prob)
        zero_x, zero_u = np.zeros(self.prob.n), np.zeros(self.prob.m)

        def feasible(offset: float) -> bool:
            for sign in (1.0, -1.0):
                x = np.zeros(self.prob.n)
                x[index] = sign * offset
                res = probe.solve(self._data(x, zero_x, zero_u))
                if res.dv is None or self.prob.max_slack(res.dv) > SLACK_TOL:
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
        """Right-hand side of the terminal set's slice at the target (xs, us) (physical deviations):
        hf_rhs - hf_target [xs; us], for the rows acting on dz = z_N - xs (physical units, so the same
        on the scaled dz with ``hf_s``). Valid for targets in the design's Theta (target_rows)."""
        return self._hf_rhs - self._hf_target @ np.concatenate([xs, us])

    def control(
        self, x: np.ndarray, xs: np.ndarray, us: np.ndarray, d: np.ndarray | None = None
    ) -> tuple[np.ndarray, bool, float]:
        """(u, solved, solve_s): the input deviation for measured deviation x and target (xs, us);
        d: the constant disturbance estimate (tracking.py), added to the nominal prediction."""
        fig = self.figures
        fig.ticks += 1
        # element-wise checks on Python floats: numpy's per-call overhead dominates at n = 4..5
        w = np.concatenate((x, xs, us))
        wl = w.tolist()
        xl = wl[: len(self._x_max)]
        for a, b in zip(xl, self._x_max, strict=True):
            if a > b or a < -b:
                fig.x_violations += 1
                break
        if self.z_pred is not None:
            err = [a - b for a, b in zip(xl, self.z_pred.tolist(), strict=True)]
            ratio = max([abs(e) / f for e, f in zip(err, self._tube, strict=True)])
            fig.tube_ticks += 1
            fig.contained += ratio <= 1.0 + 1e-9
            fig.worst_tube_ratio = max(fig.worst_tube_ratio, ratio)
            fig.last_error = tuple(err)
        else:
            fig.last_error = ()
        if not all(map(math.isfinite, wl)):
            return self._fallback(x, 0.0)
        # The plan starts from x projected onto Z (the figures above see x itself). Outside X the
        # linear model is far from the plant, and the exact penalty, a thousand times the cost, makes
        # the QP chase the violations it predicts instead of regulating: a gust's alpha of -0.35 rad
        # (X: +-0.12) gave a nose-down elevator and full throttle in a 40 m dive (issue 10, 8 m/s
        # moderate turbulence, where alpha leaves X on a third of the ticks).
        projected = [min(max(a, lo), hi) for a, (lo, hi) in zip(xl, self._plan_box, strict=True)]
        if projected != xl:
            w[: len(xl)] = projected
        s_dz0, s_xs, s_us, s_hf, s_f, s_lo, s_hi, s_post = self._q_slices
        q = self._q_of_w @ w
        q += self._q0
        cond = (self.prob, q[s_f], q[s_lo], q[s_hi])
        data = QpData(q[s_dz0], q[s_xs], q[s_us], self.z_lo, self.z_hi, self.v_lo, self.v_hi, q[s_hf], cond)
        res = self.backend.solve(data)
        if res.dv0 is None:
            return self._fallback(x, res.solve_s)
        # any slack means the hard QP was infeasible (the exact penalty gives zero slack otherwise)
        soft = self.prob.max_slack(res.dv) > SLACK_TOL
        fig.soft_ticks += soft
        post = self._post_of_y @ res.dv  # [u; z+ without d] (``_apply``), a fresh array
        post += q[s_post]
        m = self.prob.m
        z_next = post[m:]
        if d is not None:
            z_next += d
        self.z_pred = z_next
        self._plan = (data, res.dv, xs, us)
        self._plan_z = self._plan_v = None
        self._plan_stage, self._plan_h_shift = 1, 0.0
        u = self._clip_counted(post[:m])
        if soft:
            # The hard QP was infeasible (a disturbance beyond W): the soft plan minimises the largest
            # predicted violation first, which is no control law (at a 9 m/s sideslip it held the
            # aileron to limit the sideslip's growth and let a 60 deg bank become a spiral, issue 10).
            # The design's LQR law flies such ticks, on the measured state, clipped to U.
            u = np.minimum(np.maximum(us + self.axis.k_lqr @ (x - xs), self._u_lo), self._u_hi)
        return u, True, res.solve_s

    def _clip_counted(self, u: np.ndarray) -> np.ndarray:
        """u clipped to U, a demand beyond U (by more than U_ROUNDING) counted as a U violation
        (Python floats: m = 1..2)."""
        out, beyond = [], False
        for a, lo, hi in zip(u.tolist(), self._u_min, self._u_max, strict=True):
            if a > hi:
                beyond = beyond or a > hi + U_ROUNDING
                a = hi
            elif a < lo:
                beyond = beyond or a < lo - U_ROUNDING
                a = lo
            out.append(a)
        self.figures.u_violations += beyond
        return np.array(out)

    def _fallback(self, x: np.ndarray, solve_s: float) -> tuple[np.ndarray, bool, float]:
        """A failed solve: the shifted previous plan v_j with the tube law K (x - z_j), clipped to U;
        past the plan's last stage the terminal law u_s + K_lqr (z - x_s) on the plan's own nominal
        (the candidate of the recursive-feasibility argument). Without a plan (a failure before the
        first solve) trim is held."""
        ax, fig = self.axis, self.figures
        fig.fallbacks += 1
        if self._plan is None:
            self.z_pred = None
            return np.clip(np.zeros(self.prob.m), ax.u_min, ax.u_max), False, solve_s
        data, y, xs, us = self._plan
        if self._plan_z is None:
            self._plan_z = xs + self.prob.trajectory(data, y) * self.dx
            self._plan_v = us + self.prob.split(y)[0].reshape(self.prob.N, self.prob.m) * self.du
        j = self._plan_stage
        if j < self.prob.N:
            z, v, z_next = self._plan_z[j].copy(), self._plan_v[j], self._plan_z[j + 1].copy()
        else:  # the plan's tail: the terminal law on its last nominal, which then moves on
            z = self._plan_z[-1].copy()
            v = us + ax.k_lqr @ (z - xs)
            self._plan_z[-1] = xs + (ax.ad + ax.bd @ ax.k_lqr) @ (z - xs)
            z_next = self._plan_z[-1].copy()
        if self._plan_h_shift:  # the plan's h~ in the anchor of this tick (lon only moves it)
            z[H_INDEX] -= self._plan_h_shift
            z_next[H_INDEX] -= self._plan_h_shift
        feedback = x - z
        u = v + ax.k_tube @ feedback if np.all(np.isfinite(feedback)) else v
        self.z_pred = z_next
        self._plan_stage = j + 1
        return self._clip_counted(u), False, solve_s

    def shift_h(self, delta_m: float, h_index: int = H_INDEX) -> None:
        """Move the nominal h~ when its anchor moves by delta_m (m), so x - z keeps its meaning."""
        if delta_m == 0.0:  # the anchor held (the common tick): nothing moves
            return
        if self.z_pred is not None:
            self.z_pred = self.z_pred.copy()
            self.z_pred[h_index] -= delta_m
        self._plan_h_shift += delta_m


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
        #: the rate-limited references the MPC tracks (shaping.py), for a design whose W was measured
        #: with them (design/weights.py ``design_w``: "measured"); a design on the paper's W flies the
        #: references as given
        measured = artifact.summary.get("lon", {}).get("w_source") == "measured"
        self.ramp = ReferenceRamp() if measured else None
        weight = INITIAL_STATE_WEIGHT if measured else 0.0
        self.lon = AxisMpc(lon, variant, backend, weight)
        self.lat = AxisMpc(lat, variant, backend, weight)
        self.gate = RateGate(artifact.lon.ts_s)
        # The altitude error the QP sees stays inside the window the hard QP is feasible from at trim,
        # with room for the other states being off trim while the aircraft climbs: a reference step
        # then needs no slack, which stays for what disturbances do.
        window = self.lon.feasible_offset(H_INDEX, float(min(lon.z_max[H_INDEX], -lon.z_min[H_INDEX])))
        self.tracking.h_clip = min(self.tracking.h_clip, ALTITUDE_WINDOW_FRACTION * window)
        self._reset_inner()

    def _reset_inner(self) -> None:
        self.tracking.reset()
        if self.ramp is not None:
            self.ramp.reset()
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
        if self.ramp is not None:
            airspeed_ref, altitude_ref, roll_ref = self.ramp.step(
                (state.airspeed_mps, state.altitude_m, state.roll_rad),
                (airspeed_ref, altitude_ref, roll_ref),
                period,
            )
        tg = self.tracking.targets(state, airspeed_ref, altitude_ref, roll_ref, period, applied=self._held)
        if self._anchor is not None:
            self.lon.shift_h(tg.h_anchor - self._anchor)
        self._anchor = tg.h_anchor
        u_lon, ok_lon, t_lon = self.lon.control(tg.x_lon, tg.xs_lon, tg.us_lon, tg.d_lon)
        u_lat, ok_lat, t_lat = self.lat.control(tg.x_lat, tg.xs_lat, tg.us_lat, tg.d_lat)
        self.status.qp_solves += 2
        self.status.qp_fallbacks += (not ok_lon) + (not ok_lat)
        self.status.last_solve_s = t_lon + t_lat
        self._held = (trim.throttle + u_lon[0], trim.elevator_rad + u_lon[1], trim.aileron_rad + u_lat[0])
        return self._held
