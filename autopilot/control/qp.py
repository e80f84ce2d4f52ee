"""The nominal MPC problem of one axis and its three QP back ends (DAQP, OSQP, Clarabel).

Problem (scaled coordinates, deviations from the steady-state target (x_s, u_s)):
    min sum_{i<N} dz_i' Q dz_i + dv_i' R dv_i + dz_N' P dz_N
    s.t. dz_{i+1} = A dz_i + B dv_i, dz_0 given,
         z_lo_i <= dz_i + x_s <= z_hi_i (i = 1..N), v_lo_i <= dv_i + u_s <= v_hi_i (i = 0..N-1),
         H_f dz_N <= h_f (terminal set, right-hand side already shifted to the target).
DAQP and Clarabel solve the condensed form (dz = Phi dz_0 + Gamma dv); OSQP the sparse form,
warm-started. Each back end returns the first move dv_0 or None when it fails; it never raises.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

BIG = 1e20  # "no bound" for solvers that want finite numbers


@dataclass
class QpResult:
    """First move dv_0 (scaled) or None on failure; solver-reported solve time (s); full dv if solved."""

    dv0: np.ndarray | None
    solve_s: float
    dv: np.ndarray | None = None


@dataclass
class QpData:
    """The data of one solve (scaled): dz0 = z0 - x_s; target (xs, us); z_lo, z_hi (N, n) stage state
    bounds for i = 1..N; v_lo, v_hi (N, m) stage input bounds; hf_rhs the shifted terminal rhs."""

    dz0: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    z_lo: np.ndarray
    z_hi: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    hf_rhs: np.ndarray


class MpcProblem:
    """Condensed matrices of the nominal MPC for (A, B, Q, R, P, H_f) in scaled coordinates."""

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        q: np.ndarray,
        r: np.ndarray,
        p: np.ndarray,
        hf: np.ndarray,
        horizon: int,
    ):
        n, m = b.shape
        self.n, self.m, self.N = n, m, horizon
        self.a, self.b, self.q, self.r, self.p, self.hf = a, b, q, r, p, hf
        phi = np.zeros((horizon * n, n))
        gamma = np.zeros((horizon * n, horizon * m))
        power = np.eye(n)
        for i in range(horizon):
            power = a @ power
            phi[i * n : (i + 1) * n] = power
            for j in range(i + 1):
                gamma[i * n : (i + 1) * n, j * m : (j + 1) * m] = np.linalg.matrix_power(a, i - j) @ b
        qbar = np.kron(np.eye(horizon), q)
        qbar[-n:, -n:] = p
        rbar = np.kron(np.eye(horizon), r)
        self.phi, self.gamma = phi, gamma
        self.h = 2.0 * (gamma.T @ qbar @ gamma + rbar)
        self.h = 0.5 * (self.h + self.h.T)
        self.f_of_x = 2.0 * gamma.T @ qbar @ phi
        self.a_general = np.vstack([gamma, hf @ gamma[-n:]])
        self.hf_phi = hf @ phi[-n:]
        self.n_vars = horizon * m
        self.n_general = horizon * n + hf.shape[0]

    def condensed(self, d: QpData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Condensed data for one solve: (f, lower, upper); bounds are [simple (N m); general]."""
        f = self.f_of_x @ d.dz0
        free = self.phi @ d.dz0
        lo = np.concatenate(
            [(d.v_lo - d.us).ravel(), (d.z_lo - d.xs).ravel() - free, np.full(len(d.hf_rhs), -BIG)]
        )
        hi = np.concatenate(
            [(d.v_hi - d.us).ravel(), (d.z_hi - d.xs).ravel() - free, d.hf_rhs - self.hf_phi @ d.dz0]
        )
        return f, lo, hi


class DaqpBackend:
    """DAQP on the condensed QP; the Model keeps its working set between solves (warm start)."""

    name = "daqp"

    def __init__(self, prob: MpcProblem):
        import daqp

        self._daqp = daqp
        self.prob = prob
        self.model = None
        self.sense = np.zeros(prob.n_vars + prob.n_general, dtype=np.int32)

    def solve(self, data: QpData) -> QpResult:
        f, lo, hi = self.prob.condensed(data)
        try:
            if self.model is None:
                self.model = self._daqp.Model()
                flag, _ = self.model.setup(self.prob.h, f, self.prob.a_general, hi, lo, self.sense)
                if flag < 0:
                    self.model = None
                    return QpResult(None, 0.0)
            else:
                self.model.update(f=f, bupper=hi, blower=lo)
            x, _, flag, info = self.model.solve()
        except Exception:  # noqa: BLE001 - a solver failure must never reach the flight loop
            self.model = None
            return QpResult(None, 0.0)
        solve_s = float(info.get("solve_time", 0.0)) if isinstance(info, dict) else 0.0
        if flag <= 0:
            self.model = None  # a failed working set is not a good warm start
            return QpResult(None, solve_s)
        x = np.asarray(x)
        return QpResult(x[: self.prob.m].copy(), solve_s, x)


class ClarabelBackend:
    """Clarabel (interior point) on the condensed QP, rebuilt per solve with the fixed sparsity."""

    name = "clarabel"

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
        except Exception:  # noqa: BLE001
            self.solver = None
            return QpResult(None, 0.0)
        if str(sol.status) not in ("Solved", "SolverStatus.Solved"):
            return QpResult(None, float(sol.solve_time))
        x = np.asarray(sol.x)
        return QpResult(x[: self.prob.m].copy(), float(sol.solve_time), x)


class OsqpBackend:
    """OSQP on the sparse QP (states and inputs as variables), warm-started; only l and u change."""

    name = "osqp"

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
            res = self.solver.solve(raise_error=False)
        except Exception:  # noqa: BLE001
            return QpResult(None, 0.0)
        status = str(res.info.status).lower()
        if "solved" not in status or "inaccurate" in status:
            return QpResult(None, float(res.info.solve_time))
        dv = np.asarray(res.x[self.nz :])
        return QpResult(dv[: self.prob.m].copy(), float(res.info.solve_time), dv)


BACKENDS = {"daqp": DaqpBackend, "osqp": OsqpBackend, "clarabel": ClarabelBackend}


def make_backend(name: str, prob: MpcProblem):
    """The QP back end called ``name`` for ``prob``."""
    if name not in BACKENDS:
        raise ValueError(f"unknown QP backend {name!r} (choose from {', '.join(BACKENDS)})")
    return BACKENDS[name](prob)
