"""OSQP (ADMM) on the sparse QP, states and inputs as variables; warm-started, only l and u change."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from autopilot.control.qp.problem import MpcProblem, QpData, QpResult

#: solver runs per QP before it counts as failed
ATTEMPTS = 2


class OsqpBackend:
    """OSQP on the sparse QP: variables [dz_0..dz_N, dv_0..dv_{N-1}], constraints [dynamics; state
    bounds; input bounds; terminal set]. Only a "solved" answer counts; a stalled one gets a second
    run from its warm start."""

    def __init__(self, prob: MpcProblem):
        import osqp

        self.prob = prob
        n, m, N = prob.n, prob.m, prob.N
        nz = (N + 1) * n
        self.nz = nz
        pz = [prob.q] * N + [prob.p]
        pmat = sp.block_diag(pz + [prob.r] * N, format="csc") * 2.0
        # Dynamics: -dz_{i+1} + A dz_i + B dv_i = 0, and dz_0 = x0.
        ax = sp.kron(sp.eye(N + 1), -sp.eye(n)) + sp.kron(sp.eye(N + 1, k=-1), prob.a)
        bu = sp.kron(sp.vstack([sp.csc_matrix((1, N)), sp.eye(N)]), prob.b)
        a_eq = sp.hstack([ax, bu])
        a_z = sp.hstack([sp.csc_matrix((N * n, n)), sp.eye(N * n), sp.csc_matrix((N * n, N * m))])
        a_v = sp.hstack([sp.csc_matrix((N * m, nz)), sp.eye(N * m)])
        a_t = sp.hstack(
            [
                sp.csc_matrix((prob.hf.shape[0], N * n)),
                sp.csc_matrix(prob.hf),
                sp.csc_matrix((prob.hf.shape[0], N * m)),
            ]
        )
        self.amat = sp.vstack([a_eq, a_z, a_v, a_t], format="csc")
        self.n_eq = nz
        self.solver = osqp.OSQP()
        rows = self.amat.shape[0]
        self.solver.setup(
            P=sp.triu(pmat, format="csc"),
            q=np.zeros(pmat.shape[0]),
            A=self.amat,
            l=-np.full(rows, np.inf),
            u=np.full(rows, np.inf),
            verbose=False,
            warm_starting=True,
            eps_abs=1e-6,
            eps_rel=1e-6,
            polishing=True,
            max_iter=20000,
            rho=1.0,
            scaling=30,
            adaptive_rho=True,
        )

    def solve(self, data: QpData) -> QpResult:
        n = self.prob.n
        eq = np.zeros(self.n_eq)
        eq[:n] = -data.dz0
        lo = np.concatenate(
            [
                eq,
                (data.z_lo - data.xs).ravel(),
                (data.v_lo - data.us).ravel(),
                np.full(len(data.hf_rhs), -np.inf),
            ]
        )
        hi = np.concatenate([eq, (data.z_hi - data.xs).ravel(), (data.v_hi - data.us).ravel(), data.hf_rhs])
        try:
            self.solver.update(l=lo, u=hi)
        except Exception:  # noqa: BLE001 - a solver failure must never reach the flight loop
            return QpResult(None, 0.0)
        spent = 0.0
        # ADMM stalls on a few ill-conditioned QPs; a second run from where the first stopped (the
        # warm start) usually finishes them
        for _ in range(ATTEMPTS):
            try:
                res = self.solver.solve(raise_error=False)
            except Exception:  # noqa: BLE001
                return QpResult(None, spent)
            spent += float(res.info.solve_time)
            status = str(res.info.status).lower()
            if res.x is None or "infeasible" in status or not np.all(np.isfinite(res.x)):
                return QpResult(None, spent)
            # only "solved": an inaccurate or iteration-capped ADMM iterate can meet the bounds and still
            # be far from the optimal move
            if status == "solved":
                dv = np.asarray(res.x[self.nz :])
                return QpResult(dv[: self.prob.m].copy(), spent, dv)
        return QpResult(None, spent)
