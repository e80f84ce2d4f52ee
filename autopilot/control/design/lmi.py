"""Robust stabilising feedback by an LMI over the parameter vertices (Kothare et al. 1996, offline).

Works in scaled coordinates (x~ = Dx^-1 x, u~ = Du^-1 u) so the LMI is well conditioned.
"""

from __future__ import annotations

import itertools

import cvxpy as cp
import numpy as np

from autopilot.control.design.sets import DesignError


def robust_gain(
    vertices: list[tuple[np.ndarray, np.ndarray]],
    q: np.ndarray,
    r: np.ndarray,
    x_scale: np.ndarray,
    u_scale: np.ndarray,
    x0_fraction: float = 0.5,
) -> tuple[np.ndarray, str]:
    """K with u = K x robustly stabilising every (A_j, B_j) (discrete, physical units); returns (K, solver).

    In scaled coordinates: minimise gamma s.t. for all j
    [[S, (A_j S + B_j Y)', S Q^1/2, Y' R^1/2], [A_j S + B_j Y, S, 0, 0], [Q^1/2 S, 0, gamma I, 0],
    [R^1/2 Y, 0, 0, gamma I]] >= 0, [[1, x_i'], [x_i, S]] >= 0 for the vertices x_i of x0_fraction times
    the unit box, and [[1, Y_l], [Y_l', S]] >= 0 per input (|u~_l| <= 1 on the ellipsoid). K~ = Y S^-1.
    Clarabel first, SCS as the fallback.
    """
    dx, du = np.diag(x_scale), np.diag(u_scale)
    dxi = np.diag(1.0 / x_scale)
    scaled = [(dxi @ a @ dx, dxi @ b @ du) for a, b in vertices]
    qs, rs = dx @ q @ dx, du @ r @ du
    n, m = scaled[0][1].shape
    qh = np.linalg.cholesky(qs + 1e-12 * np.eye(n)).T
    rh = np.linalg.cholesky(rs + 1e-12 * np.eye(m)).T
    s_var = cp.Variable((n, n), symmetric=True)
    y_var = cp.Variable((m, n))
    gamma = cp.Variable()
    zero = np.zeros
    cons = []
    for a, b in scaled:
        ay = a @ s_var + b @ y_var
        cons.append(
            cp.bmat(
                [
                    [s_var, ay.T, s_var @ qh.T, y_var.T @ rh.T],
                    [ay, s_var, zero((n, n)), zero((n, m))],
                    [qh @ s_var, zero((n, n)), gamma * np.eye(n), zero((n, m))],
                    [rh @ y_var, zero((m, n)), zero((m, n)), gamma * np.eye(m)],
                ]
            )
            >> 0
        )
    for signs in itertools.product((-1.0, 1.0), repeat=n):
        x = x0_fraction * np.array(signs)
        cons.append(cp.bmat([[np.ones((1, 1)), x[None]], [x[:, None], s_var]]) >> 0)
    for lidx in range(m):
        cons.append(
            cp.bmat([[np.ones((1, 1)), y_var[lidx : lidx + 1]], [y_var[lidx : lidx + 1].T, s_var]]) >> 0
        )
    problem = cp.Problem(cp.Minimize(gamma), cons)
    for solver in ("CLARABEL", "SCS"):
        try:
            problem.solve(solver=solver)
        except cp.error.SolverError:
            continue
        if problem.status in ("optimal", "optimal_inaccurate") and s_var.value is not None:
            k_scaled = y_var.value @ np.linalg.inv(s_var.value)
            return du @ k_scaled @ dxi, solver
    raise DesignError(f"robust-gain LMI infeasible (status {problem.status!r})")


def spectral_radii(vertices: list[tuple[np.ndarray, np.ndarray]], k: np.ndarray) -> list[float]:
    """rho(A_j + B_j K) per vertex."""
    return [float(np.max(np.abs(np.linalg.eigvals(a + b @ k)))) for a, b in vertices]
