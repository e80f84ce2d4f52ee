"""Clarabel (interior point) on the condensed QP, every finite bound side as one nonnegative cone row."""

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
        rows = np.vstack([np.eye(prob.n_vars), prob.a_general])
        self.p = sp.csc_matrix(np.triu(prob.h))
        # rows <= hi where an upper bound exists, -rows <= -lo where a lower one does
        self.a = sp.csc_matrix(np.vstack([rows[prob.has_hi], -rows[prob.has_lo]]))
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False
        self.settings.tol_gap_abs = self.settings.tol_gap_rel = self.settings.tol_feas = 1e-9
        self.cones = [clarabel.NonnegativeConeT(self.a.shape[0])]
        self.solver = None

    def solve(self, data: QpData) -> QpResult:
        f, lo, hi = self.prob.condensed(data)
        b = np.concatenate([hi[self.prob.has_hi], -lo[self.prob.has_lo]])
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(b))):
            return QpResult(None, 0.0)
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
