"""Set computations of the tube design, by support functions and LPs only (no vertex enumeration).

Notation (Rakovic et al. 2005; Mayne et al. 2005; Gilbert & Tan 1991): error dynamics
e+ = A_K e + w, w in W = {|w_j| <= wbar_j}; F_s = sum_{i<s} A_K^i W; support h_S(c) = max_{x in S} c'x.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog


class DesignError(ValueError):
    """The design is infeasible (e.g. a tightening empties a constraint); the message names it."""


def mrpi_box(a_k: np.ndarray, w_max: np.ndarray, eps: float = 1e-5, s_max: int = 20000) -> tuple[int, float]:
    """Rakovic et al. 2005, Algorithm 1, for a box W = {|w| <= wbar}.

    alpha(s) = max_j (|A_K^s| wbar)_j / wbar_j; M(s) = max_j ((sum_{i<s} |A_K^i|) wbar)_j; stop at the
    first s with alpha <= eps / (eps + M). Then F(alpha, s) = (1 - alpha)^-1 F_s is an RPI outer
    approximation of F_inf with F(alpha, s) subset of F_inf + B_inf(eps). Returns (s, alpha).
    """
    n = len(w_max)
    power, acc = np.eye(n), np.zeros((n, n))
    for s in range(1, s_max + 1):
        acc += np.abs(power)
        power = a_k @ power
        alpha = float(np.max((np.abs(power) @ w_max) / w_max))
        big_m = float(np.max(acc @ w_max))
        if alpha <= eps / (eps + big_m):
            return s, alpha
    raise DesignError(f"mRPI did not converge in {s_max} terms: A + BK not Schur enough (eps {eps})")


def support_mrpi(
    directions: np.ndarray, a_k: np.ndarray, w_max: np.ndarray, s: int, alpha: float
) -> np.ndarray:
    """h_F(c) for F = (1 - alpha)^-1 sum_{i<s} A_K^i W and each row c of ``directions``.

    h_F(c) = (1 - alpha)^-1 sum_{i<s} |c' A_K^i| wbar, by the row recursion c' <- c' A_K.
    """
    c = np.atleast_2d(np.asarray(directions, dtype=float)).copy()
    acc = np.zeros(c.shape[0])
    for _ in range(s):
        acc += np.abs(c) @ w_max
        c = c @ a_k
    return acc / (1.0 - alpha)


def support_stages(directions: np.ndarray, a_k: np.ndarray, w_max: np.ndarray, horizon: int) -> np.ndarray:
    """h_{F_i}(c) for i = 0..horizon, F_i = sum_{l<i} A_K^l W (Chisci et al. 2001).

    Returns shape (horizon + 1, rows).
    """
    c = np.atleast_2d(np.asarray(directions, dtype=float)).copy()
    out = np.zeros((horizon + 1, c.shape[0]))
    for i in range(1, horizon + 1):
        out[i] = out[i - 1] + np.abs(c) @ w_max
        c = c @ a_k
    return out


def tighten_box(
    names: tuple[str, ...], lower: np.ndarray, upper: np.ndarray, support: np.ndarray, kind: str
) -> tuple[np.ndarray, np.ndarray]:
    """Pontryagin difference of a box with a symmetric set S, row by row: [lo + h_S(-e), hi - h_S(e)].

    ``support`` is h_S(e_j) per coordinate. Raises DesignError naming the first emptied constraint.
    """
    lo, hi = lower + support, upper - support
    for j, name in enumerate(names):
        if not (lo[j] < 0.0 < hi[j]):
            raise DesignError(
                f"{kind} constraint {name!r} emptied by tightening: range [{lower[j]:.4g}, "
                f"{upper[j]:.4g}] minus tube support {support[j]:.4g}"
            )
    return lo, hi


def row_max(c: np.ndarray, h: np.ndarray, rhs: np.ndarray) -> float:
    """max c'z s.t. h z <= rhs (HiGHS); +inf if unbounded."""
    res = linprog(-c, A_ub=h, b_ub=rhs, bounds=[(None, None)] * len(c), method="highs")
    if res.status == 3:
        return np.inf
    if res.status != 0:
        raise DesignError(f"terminal-set LP failed: {res.message}")
    return -float(res.fun)


def max_invariant_set(
    a_t: np.ndarray, h_c: np.ndarray, rhs_c: np.ndarray, k_max: int = 200, tol: float = 1e-9
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Gilbert & Tan 1991: O_inf = {z : H_c A_t^k z <= h_c, k = 0..k*} for z+ = A_t z.

    O_0 = {H_c z <= h_c}; at step k solve max H_c,j A_t^(k+1) z over O_k for every row j (HiGHS LP);
    stop when all optima are <= h_c,j, otherwise append the rows. Redundant rows are pruned at the end
    (one LP per row). Returns (H, h, source, k*) where source[r] is the index j of the constraint row
    H_c,j that row r descends from (so a shifted right-hand side can be rebuilt online).
    """
    h_rows, rhs, source = h_c.copy(), rhs_c.copy(), np.arange(len(rhs_c))
    power = a_t.copy()
    for k in range(k_max):
        cand = h_c @ power
        worst = np.array([row_max(c, h_rows, rhs) for c in cand])
        if np.all(worst <= rhs_c + tol):
            keep = prune_rows(h_rows, rhs)
            return h_rows[keep], rhs[keep], source[keep], k
        h_rows = np.vstack([h_rows, cand])
        rhs = np.concatenate([rhs, rhs_c])
        source = np.concatenate([source, np.arange(len(rhs_c))])
        power = a_t @ power
    raise DesignError(f"terminal set not finitely determined within {k_max} steps")


def prune_rows(h: np.ndarray, rhs: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Indices of non-redundant rows of {h z <= rhs}: row r is redundant if max h_r z over the others is
    <= rhs_r. Exact duplicates are dropped first."""
    keep = list(range(len(rhs)))
    for r in range(len(rhs)):
        others = [i for i in keep if i != r]
        if not others:
            continue
        if row_max(h[r], h[others], rhs[others]) <= rhs[r] + tol:
            keep.remove(r)
    return np.array(keep, dtype=int)


def is_positively_invariant(a_t: np.ndarray, h: np.ndarray, rhs: np.ndarray, tol: float = 1e-7) -> bool:
    """LP check that {h z <= rhs} is positively invariant under z+ = A_t z: max h_r A_t z <= rhs_r."""
    return all(row_max(c, h, rhs) <= rhs[r] + tol for r, c in enumerate(h @ a_t))
