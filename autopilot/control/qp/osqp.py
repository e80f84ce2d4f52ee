"""OSQP (ADMM) on the sparse QP, states, inputs and slacks as variables; warm-started, only l and u change."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from autopilot.control.qp.problem import PENALTY_FACTOR, MpcProblem, QpData, QpResult

#: solver runs per QP before it counts as failed
ATTEMPTS = 2


class _Sparse:
    """One OSQP instance on the sparse form of an :class:`MpcProblem`: variables [dz_0..dz_N,
    dv_0..dv_{N-1}, s], constraints [dynamics (row 0: -dz_0, given or the tube box); upper state
    rows; lower state rows; input bounds; terminal set; s >= 0; tube rows]."""

    def __init__(self, prob: MpcProblem):
        import osqp

        self.prob = prob
        n, m, big_n, ns = prob.n, prob.m, prob.N, prob.n_slack
        nz = (big_n + 1) * n
        self.nz, self.nd = nz, big_n * m
        nv = nz + self.nd + ns
        pz = [prob.q] * big_n + [prob.p]
        w0 = prob.initial_weight
        if w0 is not None:  # (z_0 - x)' W0 (z_0 - x): W0 on z_0, the linear part per solve (``solve``)
            pz[0] = prob.q + w0
        blocks = pz + [prob.r] * big_n + ([prob.slack_weight * np.eye(ns)] if ns else [])
        # The objective divided by the cost's scale (the same minimiser): under the Table I weights
        # the condensed Hessian's largest eigenvalue is 1e5..1e9 and ADMM, whose step rho is of
        # order one, then stalls on most QPs; scaled, the quadratic is of order one and rho 1e3.
        self.scale = scale = PENALTY_FACTOR / prob.penalty
        pmat = sp.block_diag(blocks, format="csc") * (2.0 * scale)
        q = np.zeros(nv)
        q[nz + self.nd :] = prob.penalty * scale
        self.q = q
        # Dynamics: -dz_{i+1} + A dz_i + B dv_i = 0 (rows 1..N); row 0 is -dz_0.
        ax = sp.kron(sp.eye(big_n + 1), -sp.eye(n)) + sp.kron(sp.eye(big_n + 1, k=-1), prob.a)
        bu = sp.kron(sp.vstack([sp.csc_matrix((1, big_n)), sp.eye(big_n)]), prob.b)
        dyn = sp.hstack([ax, bu, sp.csc_matrix((nz, ns))])
        # the condensed problem's state rows pick dz_i for i in prob.stages
        n_rows = len(prob.stages) * n
        pick = sp.hstack([sp.csc_matrix((n_rows, prob.stages[0] * n)), sp.eye(n_rows)])
        slack_upper = sp.csc_matrix(prob.a_general[:n_rows, prob.n_dv + prob.n_z0 :])
        zeros_dv = sp.csc_matrix((n_rows, self.nd))
        upper = sp.hstack([pick, zeros_dv, slack_upper])
        lower = sp.hstack([pick, zeros_dv, -slack_upper])
        a_v = sp.hstack([sp.csc_matrix((self.nd, nz)), sp.eye(self.nd), sp.csc_matrix((self.nd, ns))])
        nt = prob.n_terminal
        term_rows = prob.a_general[2 * n_rows : 2 * n_rows + nt]
        a_t = sp.hstack(
            [
                sp.csc_matrix((nt, big_n * n)),
                sp.csc_matrix(prob.hf),
                sp.csc_matrix((nt, self.nd)),
                sp.csc_matrix(term_rows[:, prob.n_dv + prob.n_z0 :]),
            ]
        )
        a_s = sp.hstack([sp.csc_matrix((ns, nz + self.nd)), sp.eye(ns)])
        blocks_a = [dyn, upper, lower, a_v, a_t, a_s]
        if prob.tube_rows is not None:
            d_rows = np.asarray(prob.tube_rows[0], float)
            blocks_a.append(sp.hstack([-sp.csc_matrix(d_rows), sp.csc_matrix((d_rows.shape[0], nv - n))]))
        amat = sp.vstack(blocks_a, format="csc")
        #: first row of the upper state rows, in the sparse constraint order
        self.state_row0 = nz
        self.solver = osqp.OSQP()
        rows = amat.shape[0]
        self.solver.setup(
            P=sp.triu(pmat, format="csc"),
            q=q,
            A=amat,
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

    def bounds(self, data: QpData) -> tuple[np.ndarray, np.ndarray]:
        """(l, u) of the sparse rows, from the condensed bounds (the same numbers, other rows)."""
        prob, n, nd = self.prob, self.prob.n, self.nd
        _, lo_c, hi_c = prob.condensed(data)
        eq_lo, eq_hi = np.zeros(self.nz), np.zeros(self.nz)
        if prob.free_initial:
            eq_lo[:n], eq_hi[:n] = -hi_c[nd : nd + n], -lo_c[nd : nd + n]
        else:
            eq_lo[:n] = eq_hi[:n] = -data.dz0
        # the condensed state rows subtract the given dz0's free response; the sparse ones do not
        z_hi = (data.z_hi - data.xs).ravel()
        z_lo = (data.z_lo - data.xs).ravel()
        if prob.stages[0] == 0:
            z_hi = np.concatenate([z_hi[:n], z_hi])
            z_lo = np.concatenate([z_lo[:n], z_lo])
        inf_s = np.full(prob.n_state_rows, np.inf)
        nt, ns = prob.n_terminal, prob.n_slack
        lo = [eq_lo, -inf_s, z_lo, lo_c[:nd], np.full(nt, -np.inf), np.zeros(ns)]
        hi = [eq_hi, z_hi, inf_s, hi_c[:nd], data.hf_rhs, np.full(ns, np.inf)]
        if prob.tube_rows is not None:
            lo.append(np.full(prob.n_tube_rows, -np.inf))
            hi.append(hi_c[prob.n_vars + 2 * prob.n_state_rows + nt :])
        return np.concatenate(lo), np.concatenate(hi)

    def solve(self, data: QpData, attempts: int):
        """(x, y, spent s) of a "solved" answer, or (None, None, spent). ADMM stalls on a few
        ill-conditioned QPs; a second run from where the first stopped (the warm start) usually
        finishes them. Only "solved" counts: an inaccurate or iteration-capped iterate can meet the
        bounds and still be far from the optimal move."""
        try:
            lo, hi = self.bounds(data)
            w0 = self.prob.initial_weight
            if w0 is None:
                self.solver.update(l=lo, u=hi)
            else:
                q = self.q.copy()
                q[: self.prob.n] = -2.0 * self.scale * (w0 @ data.dz0)
                self.solver.update(q=q, l=lo, u=hi)
        except Exception:  # noqa: BLE001 - a solver failure must never reach the flight loop
            return None, None, 0.0
        spent = 0.0
        for _ in range(attempts):
            try:
                res = self.solver.solve(raise_error=False)
            except Exception:  # noqa: BLE001
                return None, None, spent
            spent += float(res.info.solve_time)
            status = str(res.info.status).lower()
            if res.x is None or "infeasible" in status or not np.all(np.isfinite(res.x)):
                return None, None, spent
            if status == "solved":
                return np.asarray(res.x), np.asarray(res.y), spent
        return None, None, spent

    def condensed_layout(self, x: np.ndarray, n_slack: int) -> np.ndarray:
        """The sparse answer x as the condensed vector [dv; dz0 if free; s] (s zero-padded)."""
        prob = self.prob
        parts = [x[self.nz : self.nz + self.nd]]
        if prob.free_initial:
            parts.append(x[: prob.n])
        s = x[self.nz + self.nd :]
        parts.append(np.concatenate([s, np.zeros(n_slack - s.size)]))
        return np.concatenate(parts)


class OsqpBackend:
    """OSQP on the sparse form of :class:`MpcProblem`, in two phases: the hard QP first, and if it
    solves with multipliers inside the penalty (each slack group's multiplier sum below rho: the KKT
    conditions of the soft QP then hold with s = 0), that is the soft optimum; otherwise the soft QP.
    ADMM converges slowly to the soft QP's solution when the slack's dual (rho, 1e3 times the cost's
    scale) is part of it, so the first phase spares it wherever the hard QP suffices. The answer is
    returned in the condensed layout [dv; dz0; s]."""

    def __init__(self, prob: MpcProblem):
        self.prob = prob
        self.soft = _Sparse(prob)
        self.hard = _Sparse(prob.hard()) if prob.n_slack else None
        if self.hard is not None:
            # the general rows of each slack group, as rows of the hard sparse problem
            n_rows = prob.n_state_rows
            ref = self.hard.state_row0
            sparse_row = np.concatenate(
                [ref + np.arange(2 * n_rows), ref + 2 * n_rows + self.hard.nd + np.arange(prob.n_terminal)]
            )
            self.groups = [sparse_row[g] for g in prob.slack_groups()]

    def solve(self, data: QpData) -> QpResult:
        spent = 0.0
        if self.hard is not None:
            x, y, spent = self.hard.solve(data, ATTEMPTS)
            # the duals of the scaled objective are the multipliers times the scale
            bound = self.prob.penalty * self.hard.scale
            if x is not None and all(np.sum(np.abs(y[g])) < bound for g in self.groups):
                full = self.hard.condensed_layout(x, self.prob.n_slack)
                return QpResult(full[: self.prob.m].copy(), spent, full)
        x, _, more = self.soft.solve(data, ATTEMPTS)
        spent += more
        if x is None:
            return QpResult(None, spent)
        full = self.soft.condensed_layout(x, self.prob.n_slack)
        return QpResult(full[: self.prob.m].copy(), spent, full)
