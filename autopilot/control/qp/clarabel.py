"""Clarabel (interior point) on the condensed QP, the two-sided bounds as one nonnegative cone."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from autopilot.control.qp.problem import FEASIBILITY_TOL, MpcProblem, QpData, QpResult


class ClarabelBackend:
    """Clarabel on the condensed QP; the solver is built once and updated (q, b) per solve."""

    def __init__(self, prob: MpcProblem):
        import clarabel

        self._cl = clarabel
        self.prob = prob
        n = prob.n_vars
        self.p = sp.csc_matrix(np.triu(prob.h))
        two_sided = prob.a_general[: -prob.hf.shape[0]]
        self.a = sp.csc_matrix(np.vstack([np.eye(n), -np.eye(n), prob.a_general, -two_sided]))
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False
        self.settings.tol_gap_abs = self.settings.tol_gap_rel = self.settings.tol_feas = 1e-9
        self.cones = [clarabel.NonnegativeConeT(self.a.shape[0])]
        self.solver = None

    def solve(self, data: QpData) -> QpResult:
        f, lo, hi = self.prob.condensed(data)
        n, nt = self.prob.n_vars, self.prob.hf.shape[0]
        b = np.concatenate([hi[:n], -lo[:n], hi[n:], -lo[n:-nt]])
        try:
            if self.solver is None:
                self.solver = self._cl.DefaultSolver(self.p, f, self.a, b, self.cones, self.settings)
            else:
                self.solver.update(q=f, b=b)
            sol = self.solver.solve()
        except Exception:  # noqa: BLE001 - a solver failure must never reach the flight loop
            self.solver = None
            return QpResult(None, 0.0)
        status = str(sol.status).removeprefix("SolverStatus.")
        x = np.asarray(sol.x)
        if "Infeasible" in status or x.size != self.prob.n_vars or not np.all(np.isfinite(x)):
            return QpResult(None, float(sol.solve_time))
        # a stalled interior point (InsufficientProgress, AlmostSolved, ...) counts if it meets the
        # bounds DAQP meets exactly
        if status != "Solved" and self.prob.violation(data, x) > FEASIBILITY_TOL:
            return QpResult(None, float(sol.solve_time))
        return QpResult(x[: self.prob.m].copy(), float(sol.solve_time), x)
