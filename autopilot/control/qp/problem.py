"""The nominal MPC problem of one axis, the data of one solve, and the interface of a QP back end.

Problem (scaled coordinates, deviations from the steady-state target (x_s, u_s)):
    min sum_{i<N} dz_i' Q dz_i + dv_i' R dv_i + dz_N' P dz_N
    s.t. dz_{i+1} = A dz_i + B dv_i, dz_0 given,
         z_lo_i <= dz_i + x_s <= z_hi_i (i = 1..N), v_lo_i <= dv_i + u_s <= v_hi_i (i = 0..N-1),
         H_f dz_N <= h_f (terminal set, right-hand side already shifted to the target).
:meth:`MpcProblem.condensed` gives the condensed form (dz = Phi dz_0 + Gamma dv, variables dv only);
a back end may use it or build the sparse form from the problem's matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

BIG = 1e20  # "no bound" for solvers that want finite numbers
#: largest bound violation (scaled units, where X and U span +-1) of an approximate solution a back end
#: still accepts: far below any physical meaning, and above the residual an ADMM or interior-point
#: solver stalls at, so every back end accepts what DAQP's exact active set solves
FEASIBILITY_TOL = 1e-6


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


class QpBackend(Protocol):
    """One QP solver for one :class:`MpcProblem`, built once per axis (``Backend(problem)``) and then
    called every MPC tick. ``solve`` returns the first move or ``QpResult(None, ...)`` on any failure;
    it never raises, because a solver failure must not reach the flight loop (the TRMPC falls back)."""

    def __init__(self, prob: MpcProblem) -> None: ...

    def solve(self, data: QpData) -> QpResult: ...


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

    def violation(self, d: QpData, dv: np.ndarray) -> float:
        """The largest violation of the condensed bounds by the input sequence dv (scaled)."""
        _, lo, hi = self.condensed(d)
        rows = np.concatenate([dv, self.a_general @ dv])
        return float(max(np.max(lo - rows), np.max(rows - hi), 0.0))

    def condensed(self, d: QpData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Condensed data for one solve: min 0.5 dv' h dv + f' dv s.t. lower <= [dv; a_general dv] <= upper.

        Returns (f, lower, upper); bounds are [simple (N m); general (N n state rows, then terminal)],
        terminal rows one-sided (lower -BIG).
        """
        f = self.f_of_x @ d.dz0
        free = self.phi @ d.dz0
        lo = np.concatenate(
            [(d.v_lo - d.us).ravel(), (d.z_lo - d.xs).ravel() - free, np.full(len(d.hf_rhs), -BIG)]
        )
        hi = np.concatenate(
            [(d.v_hi - d.us).ravel(), (d.z_hi - d.xs).ravel() - free, d.hf_rhs - self.hf_phi @ d.dz0]
        )
        return f, lo, hi
