"""Set computations of the tube design, by support functions and LPs only (no vertex enumeration).

Notation (Rakovic et al. 2005; Mayne et al. 2005; Gilbert & Tan 1991): error dynamics
e+ = A_K e + w, w in W = {|w_j| <= wbar_j}; F_s = sum_{i<s} A_K^i W; support h_S(c) = max_{x in S} c'x.
"""

from __future__ import annotations

import highspy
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


class PolytopeLp:
    """max c'z over {h z <= rhs} for many objectives c: one HiGHS model, warm-started between solves
    (the set algorithms solve hundreds of LPs over one polytope). Rows can be appended and relaxed."""

    def __init__(self, h: np.ndarray, rhs: np.ndarray):
        self._lp = highspy.Highs()
        self._lp.setOptionValue("output_flag", False)
        self.n = h.shape[1]
        self._cols = np.arange(self.n, dtype=np.int32)
        inf = highspy.kHighsInf
        self._lp.addVars(self.n, np.full(self.n, -inf), np.full(self.n, inf))
        self._lp.changeObjectiveSense(highspy.ObjSense.kMaximize)
        self.rhs: list[float] = []
        self._rows: list[np.ndarray] = []
        self._active: list[bool] = []
        self._fallback_duals: np.ndarray | None = None
        self.add(h, rhs)

    def add(self, h: np.ndarray, rhs: np.ndarray) -> None:
        for row, bound in zip(np.atleast_2d(h), np.atleast_1d(rhs), strict=True):
            values = np.asarray(row, dtype=float)
            self._lp.addRow(-highspy.kHighsInf, float(bound), self.n, self._cols, values)
            self.rhs.append(float(bound))
            self._rows.append(values)
            self._active.append(True)

    def relax(self, r: int, relaxed: bool = True) -> None:
        """Drop row r from the set (``relaxed``) or put it back."""
        self._lp.changeRowBounds(r, -highspy.kHighsInf, highspy.kHighsInf if relaxed else self.rhs[r])
        self._active[r] = not relaxed

    def max(self, c: np.ndarray) -> float:
        """max c'z over the set; +inf if unbounded; DesignError if the set is empty or HiGHS fails.

        A warm start that loses its way (status "Unknown") is solved once more from scratch, then by
        a one-off solve of the same rows (:func:`row_max`)."""
        c = np.asarray(c, dtype=float)
        self._fallback_duals = None
        self._lp.changeColsCost(self.n, self._cols, c)
        for _ in range(2):
            self._lp.run()
            status = self._lp.getModelStatus()
            if status == highspy.HighsModelStatus.kOptimal:
                return float(self._lp.getInfo().objective_function_value)
            if status == highspy.HighsModelStatus.kUnbounded:
                return np.inf
            if status == highspy.HighsModelStatus.kInfeasible:
                raise DesignError("set LP failed: the set is empty")
            self._lp.clearSolver()
        active = np.array(self._active)
        res = linprog(
            -c,
            A_ub=np.array(self._rows)[active],
            b_ub=np.array(self.rhs)[active],
            bounds=[(None, None)] * self.n,
            method="highs",
        )
        if res.status == 3:
            return np.inf
        if res.status != 0:
            raise DesignError(f"set LP failed: {res.message}")
        self._fallback_duals = np.zeros(len(self.rhs))
        self._fallback_duals[active] = -res.ineqlin.marginals
        return -float(res.fun)

    def duals(self) -> np.ndarray:
        """The row duals lambda >= 0 of the last solve (lambda' h = c at the optimum)."""
        if self._fallback_duals is not None:
            return np.maximum(self._fallback_duals, 0.0)
        return np.maximum(np.array(self._lp.getSolution().row_dual), 0.0)


def max_invariant_set(
    a_t: np.ndarray,
    h_c: np.ndarray,
    rhs_c: np.ndarray,
    k_max: int = 400,
    tol: float = 1e-9,
    disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Gilbert & Tan 1991: O_inf = {z : H_c A_t^k z <= h_c, k = 0..k*} for z+ = A_t z; with a
    ``disturbance`` (E, dbar), z+ = A_t z + E d, |d| <= dbar, the maximal robust positively invariant
    set of Kolmanovsky & Gilbert 1998: the rhs of step k is h_c - sum_{j<k} h_D(H_c A_t^j), with
    h_D(c) = |c E| dbar.

    At step k solve max H_c,j A_t^(k+1) z over O_k for every row j (HiGHS LP); stop when all optima
    are within their rhs, else append the violated rows (a row implied by O_k is implied by every
    later O_k' subset of O_k). Redundant rows are pruned at the end (one LP per row). Returns
    (H, h, source, k*): source[r] is the index j of the constraint row H_c,j that row r descends from.
    """
    h_rows, rhs, source = h_c.copy(), rhs_c.copy(), np.arange(len(rhs_c))
    power, tightening = a_t.copy(), np.zeros(len(rhs_c))
    e_map, d_max = disturbance if disturbance is not None else (None, None)
    lp = PolytopeLp(h_rows, rhs)
    for k in range(k_max):
        if e_map is not None:
            tightening = tightening + np.abs(h_c @ np.linalg.matrix_power(a_t, k) @ e_map) @ d_max
        cand, cand_rhs = h_c @ power, rhs_c - tightening
        worst = np.array([lp.max(c) for c in cand])
        violated = worst > cand_rhs + tol
        if not np.any(violated):
            keep = prune_rows(h_rows, rhs)
            return h_rows[keep], rhs[keep], source[keep], k
        lp.add(cand[violated], cand_rhs[violated])
        h_rows = np.vstack([h_rows, cand[violated]])
        rhs = np.concatenate([rhs, cand_rhs[violated]])
        source = np.concatenate([source, np.flatnonzero(violated)])
        power = a_t @ power
    raise DesignError(f"terminal set not finitely determined within {k_max} steps")


def prune_rows(h: np.ndarray, rhs: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Indices of non-redundant rows of {h z <= rhs}: row r is redundant if max h_r z over the others is
    <= rhs_r (then it is dropped for the rows after it)."""
    lp = PolytopeLp(h, rhs)
    keep = []
    for r in range(len(rhs)):
        lp.relax(r)
        if lp.max(h[r]) <= rhs[r] + tol:
            continue
        lp.relax(r, relaxed=False)
        keep.append(r)
    return np.array(keep, dtype=int)


def is_positively_invariant(
    a_t: np.ndarray,
    h: np.ndarray,
    rhs: np.ndarray,
    tol: float = 1e-7,
    disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> bool:
    """LP check that {h z <= rhs} is positively invariant under z+ = A_t z (max h_r A_t z <= rhs_r), or,
    with a ``disturbance`` (E, dbar), robustly so under z+ = A_t z + E d, |d| <= dbar:
    max h_r A_t z + |h_r E| dbar <= rhs_r."""
    margin = np.zeros(len(rhs)) if disturbance is None else np.abs(h @ disturbance[0]) @ disturbance[1]
    lp = PolytopeLp(h, rhs)
    return all(lp.max(c) + margin[r] <= rhs[r] + tol for r, c in enumerate(h @ a_t))


def modal_rpi(a_k: np.ndarray, w_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A coarse RPI polytope {D e <= h} of e+ = A_K e + w, w in W, from the real modal form of A_K.

    With y = T e (T^-1 J T = A_K, J block-diagonal): a real mode lambda bounds |y_b| by
    h = h_{TW}(1) / (1 - |lambda|); a complex pair rho e^(+-i omega) is bounded by a regular K-gon
    (inradius h, outer faces c_k, K >= pi / arccos(rho) + 1 so that rho / cos(pi / K) < 1):
    max_{polygon} c_k J y <= rho h / cos(pi / K), hence h = max_k h_{TW}(c_k) / (1 - rho / cos(pi / K)).
    The product of the block sets is RPI; it seeds :func:`rpi_polytope`.
    """
    lam, vec = np.linalg.eig(a_k)
    cols, blocks, done = [], [], set()
    for i, value in enumerate(lam):
        if i in done:
            continue
        if abs(value.imag) < 1e-12:
            cols.append(vec[:, i].real)
            blocks.append((1, abs(value.real)))
            done.add(i)
        else:
            others = [j for j in range(len(lam)) if j not in done and j != i]
            pair = min(others, key=lambda j: abs(lam[j] - value.conj()))
            cols += [vec[:, i].real, vec[:, i].imag]
            blocks.append((2, abs(value)))
            done |= {i, pair}
    t = np.linalg.inv(np.array(cols).T)
    rows, rhs, pos = [], [], 0
    for dim, rho in blocks:
        if dim == 1:
            faces, outer = np.array([[1.0], [-1.0]]), 1.0
        else:
            k = 2 * max(2, int(np.ceil(0.5 * (np.pi / np.arccos(rho) + 1))))  # even: P = -P
            angles = 2.0 * np.pi * np.arange(k) / k
            faces, outer = np.c_[np.cos(angles), np.sin(angles)], 1.0 / np.cos(np.pi / k)
        block_rows = faces @ t[pos : pos + dim]
        pos += dim
        rows.append(block_rows)
        rhs.append(np.full(len(block_rows), np.max(np.abs(block_rows) @ w_max) / (1.0 - rho * outer)))
    return np.vstack(rows), np.concatenate(rhs)


def rpi_polytope(
    a_k: np.ndarray, w_max: np.ndarray, base_rows: np.ndarray, blocks: int = 2, iterations: int = 50
) -> tuple[np.ndarray, np.ndarray, int]:
    """A small RPI polytope P = {D e <= h} of e+ = A_K e + w, w in W (Mayne et al. 2005's tube S).

    Template D = [D_0; D_0 A_K; ...; D_0 A_K^blocks; D_m] (D_0 = ``base_rows``, D_m the modal rows of
    :func:`modal_rpi`). P(h) is RPI iff T(h) <= h, T_r(h) = max_{D e <= h} D_r A_K e + h_W(D_r). Policy
    iteration (Gaubert et al. 2007): at an RPI h, the LP duals lambda_r >= 0 (lambda_r' D = D_r A_K)
    give T_r(h') <= lambda_r' h' for every h', so the LP min sum_r h'_r / h_r s.t.
    h' >= Lambda h' + h_W(D) returns an RPI h' <= h; repeat until h stops shrinking. Starts from the
    modal set (RPI) with the template rows at their support over it. LPs run in coordinates scaled by
    the modal set's box. Returns (D, h, policy iterations) with redundant rows pruned.
    """
    d_m, h_m = modal_rpi(a_k, w_max)
    n = len(w_max)
    box = np.array([row_max(e, d_m, h_m) for e in np.eye(n)])
    a_s, w_s = a_k * box[None, :] / box[:, None], w_max / box
    template, c = [], np.atleast_2d(np.asarray(base_rows, dtype=float))
    for _ in range(blocks + 1):
        template.append(c)
        c = c @ a_k
    rows = np.vstack([*template, d_m]) * box[None, :]
    h_w = np.abs(rows) @ w_s
    n_t = len(rows) - len(h_m)
    h = np.concatenate([[row_max(r, rows[n_t:], h_m) for r in rows[:n_t]], h_m])
    steps = 0
    for steps in range(1, iterations + 1):  # noqa: B007 (the count is returned)
        lp = PolytopeLp(rows, h)
        duals = []
        for r in rows:
            lp.max(r @ a_s)
            duals.append(lp.duals())
        duals = np.array(duals)
        res = linprog(
            1.0 / h, A_ub=duals - np.eye(len(h)), b_ub=-h_w, bounds=[(0, None)] * len(h), method="highs"
        )
        if res.status != 0:
            raise DesignError(f"tube RPI policy-iteration LP failed: {res.message}")
        shrink = float(np.max((h - res.x) / h))
        h = np.minimum(h, res.x)
        if shrink <= 1e-6:
            break
    keep = prune_rows(rows, h)
    return rows[keep] / box[None, :], h[keep], steps
