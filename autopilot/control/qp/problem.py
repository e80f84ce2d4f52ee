"""The MPC problem of one axis, the data of one solve, and the interface of a QP back end.

Problem (scaled coordinates: each state divided by its X half-width, each input by its U half-range;
deviations from the steady-state target (x_s, u_s)):
    min  sum_{i<N} dz_i' Q dz_i + dv_i' R dv_i + dz_N' P dz_N + sum_k (rho s_k + eps s_k^2)
    s.t. dz_{i+1} = A dz_i + B dv_i,
         z_lo_i - s_g(i) <= dz_i + x_s <= z_hi_i + s_g(i)   (state rows, soft),
         v_lo_i <= dv_i + u_s <= v_hi_i                     (input rows, hard: U is physical),
         H_f dz_N <= h_f + s_t                               (terminal set, soft),
         s >= 0,
and the initial state either given (dz_0 = x - x_s, the measured deviation) or, with
``free_initial``, a decision variable with x - z_0 in F, the tube (Mayne, Seron & Rakovic 2005):
the box |x_j - z_0j| <= f_j and the rows D (x - z_0) <= h of an H-representation of an outer set
of F. z_0 = x always meets that constraint (0 is in F), so it is hard. With a free z_0 the state
rows include stage 0.

Slack layout (``soft``): one slack per state coordinate for the stages the controller cannot steer
away from (stage 1; with a free z_0 also stage 0) -- "near", one per coordinate shared by stages
2..N -- "far", and one for all terminal rows. A slack shared over stages is an exact-penalty
relaxation as good as one per row: the penalty is rho * max over the shared rows' violation.

Exactness (Kerrigan & Maciejowski 2000): if the hard QP (s = 0) is feasible with multipliers
lambda >= 0, then J(dv) + sum_ij lambda_ij g_ij(dv) >= J* for every dv (convexity), so for a shared
slack s_g >= max_{rows of g} g_ij the soft cost is >= J* + sum_g (rho - sum_{rows of g} lambda) s_g.
With rho above the largest multiplier sum of a slack group (the dual norm of this penalty) the soft
optimum is the hard one with s = 0. ``penalty`` is chosen as PENALTY_FACTOR times the cost's scale
(the largest eigenvalue of the condensed Hessian): a multiplier is a cost gradient divided by a
constraint's gradient, and in scaled coordinates every row's gradient is of order one. Multipliers
grow without bound as a QP approaches the edge of hard feasibility, so no finite rho is exact there
(the soft QP then trades a little slack for cost); test_qp_soft.py measures the multiplier sums of
hard-feasible QPs from states across X (largest 0.054 rho, both weight sets, all variants) and
asserts they stay below rho and that the soft solution is the hard one.

:meth:`MpcProblem.condensed` gives the condensed form (variables y = [dv; dz_0 if free; s]); a back
end may use it or build a sparse form from the problem's matrices (``a``, ``b``, ``q``, ...).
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
#: a slack above this (scaled units: a fraction of a state's X half-width) means the hard problem
#: was infeasible; below it is solver tolerance
SLACK_TOL = 1e-5
#: L1 penalty weight rho = PENALTY_FACTOR * largest eigenvalue of the condensed Hessian
PENALTY_FACTOR = 1e3
#: quadratic slack weight eps = QUADRATIC_SLACK * rho: keeps the Hessian positive definite (DAQP)
#: and the slack unique, too small to trade against the L1 term
QUADRATIC_SLACK = 1e-3


@dataclass(slots=True)
class QpResult:
    """First move dv0 (scaled) or None on failure; solver-reported solve time (s); the full condensed
    variable vector y = [dv; dz0 if free; s] if solved (see MpcProblem.split)."""

    dv0: np.ndarray | None
    solve_s: float
    dv: np.ndarray | None = None


@dataclass(slots=True)
class QpData:
    """The data of one solve (scaled): dz0 = x - x_s, the measured deviation (the initial state, or
    the centre of the tube around the free initial state); target (xs, us); z_lo, z_hi (N, n) stage
    state bounds for i = 1..N (stage 0 of a free initial state uses those of stage 1); v_lo, v_hi (N, m)
    stage input bounds; hf_rhs the shifted terminal rhs. condensed: (problem, f, lower, upper), what
    ``problem.condensed`` gives for this data, when its maker evaluated it already (the TRMPC computes
    it in the same product as the fields, trmpc.AxisMpc); another problem (OSQP's hard one, another
    back end's) computes its own. None: computed on demand."""

    dz0: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    z_lo: np.ndarray
    z_hi: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    hf_rhs: np.ndarray
    condensed: tuple[MpcProblem, np.ndarray, np.ndarray, np.ndarray] | None = None


class QpBackend(Protocol):
    """One QP solver for one :class:`MpcProblem`, built once per axis (``Backend(problem)``) and then
    called every MPC tick. ``solve`` returns the first move or ``QpResult(None, ...)`` on any failure;
    it never raises, because a solver failure must not reach the flight loop (the TRMPC falls back)."""

    def __init__(self, prob: MpcProblem) -> None: ...

    def solve(self, data: QpData) -> QpResult: ...


class MpcProblem:
    """Condensed matrices of the MPC for (A, B, Q, R, P, H_f) in scaled coordinates.

    free_initial: z_0 is a decision variable with x - z_0 in F, F outer-bounded by its box hull
    ``tube_box`` (n half-widths, scaled; simple bounds on z_0) and, if given, ``tube_rows`` = (D, h):
    {e : D e <= h} (D acting on scaled e; general rows); ``initial_weight`` W0 (n x n, scaled), if
    given, adds (z_0 - x)' W0 (z_0 - x) to the cost. soft: the
    state and terminal rows get the slack variables of the module docstring (False: the hard problem,
    for tests and comparisons).
    """

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        q: np.ndarray,
        r: np.ndarray,
        p: np.ndarray,
        hf: np.ndarray,
        horizon: int,
        *,
        free_initial: bool = False,
        tube_box: np.ndarray | None = None,
        tube_rows: tuple[np.ndarray, np.ndarray] | None = None,
        initial_weight: np.ndarray | None = None,
        soft: bool = True,
    ):
        n, m = b.shape
        big_n = horizon
        self._args = (a, b, q, r, p, hf, horizon)
        self._options = {
            "free_initial": free_initial,
            "tube_box": tube_box,
            "tube_rows": tube_rows,
            "initial_weight": initial_weight,
        }
        if big_n < 2:
            raise ValueError(f"MPC horizon must be >= 2 (got {big_n})")
        if free_initial and tube_box is None:
            raise ValueError("a free initial state needs the tube's box hull (tube_box)")
        self.n, self.m, self.N = n, m, big_n
        self.a, self.b, self.q, self.r, self.p, self.hf = a, b, q, r, p, hf
        self.free_initial, self.soft = free_initial, soft
        self.tube_box = None if tube_box is None else np.asarray(tube_box, float)
        self.tube_rows = tube_rows if free_initial else None
        nt = hf.shape[0]
        # Phi_i, Gamma_i for stages 0..N: dz_i = Phi_i dz_0 + Gamma_i dv
        phi = np.zeros(((big_n + 1) * n, n))
        gamma = np.zeros(((big_n + 1) * n, big_n * m))
        phi[:n] = np.eye(n)
        powers = [np.eye(n)]
        for _ in range(big_n):
            powers.append(a @ powers[-1])
        for i in range(1, big_n + 1):
            phi[i * n : (i + 1) * n] = powers[i]
            for j in range(i):
                gamma[i * n : (i + 1) * n, j * m : (j + 1) * m] = powers[i - 1 - j] @ b
        self.phi, self.gamma = phi, gamma
        # cost on stages 1..N (Q, ..., Q, P), plus Q on stage 0 when z_0 is a decision
        qbar = np.kron(np.eye(big_n + 1), q)
        qbar[-n:, -n:] = p
        if not free_initial:
            qbar[:n, :n] = 0.0
        rbar = np.kron(np.eye(big_n), r)
        nd, nz0 = big_n * m, (n if free_initial else 0)
        n_slack = (2 * n + 1) if soft else 0
        self.n_dv, self.n_z0, self.n_slack = nd, nz0, n_slack
        self.n_vars = nd + nz0 + n_slack
        # the decision part [dv; dz0]: dz_all = G y_d (+ phi dz0 when dz0 is given)
        g = np.hstack([gamma, phi]) if free_initial else gamma
        h_d = 2.0 * (g.T @ qbar @ g)
        h_d[:nd, :nd] += 2.0 * rbar
        w0 = None
        #: W0 of the (z_0 - x)' W0 (z_0 - x) cost, None without one (scaled)
        self.initial_weight = None
        if free_initial and initial_weight is not None:
            # (z_0 - x)' W0 (z_0 - x): the nominal stays at the measured state unless a constraint
            # needs it elsewhere in the tube
            w0 = self.initial_weight = np.asarray(initial_weight, float)
            h_d[nd : nd + n, nd : nd + n] += 2.0 * w0
        h_d = 0.5 * (h_d + h_d.T)
        self.penalty = PENALTY_FACTOR * float(np.linalg.eigvalsh(h_d).max())
        self.slack_weight = QUADRATIC_SLACK * self.penalty
        self.h = np.zeros((self.n_vars, self.n_vars))
        self.h[: nd + nz0, : nd + nz0] = h_d
        self.h[nd + nz0 :, nd + nz0 :] = 2.0 * self.slack_weight * np.eye(n_slack)
        self.f_const = np.zeros(self.n_vars)
        self.f_const[nd + nz0 :] = self.penalty
        # f's dependence on the given dz0 (fixed initial state only)
        self.f_of_x = np.zeros((self.n_vars, n))
        if not free_initial:
            self.f_of_x[:nd] = 2.0 * gamma.T @ qbar @ phi
        elif w0 is not None:
            self.f_of_x[nd : nd + n] = -2.0 * w0
        # state rows: stages 0..N with a free z_0, 1..N otherwise
        first = 0 if free_initial else 1
        self.stages = list(range(first, big_n + 1))
        rows_d = g[first * n :]
        ns = len(self.stages) * n
        slack_cols = np.zeros((ns, n_slack))
        term_cols = np.zeros((nt, n_slack))
        if soft:
            for k, i in enumerate(self.stages):
                group = 0 if i <= 1 else n  # near (stages 0, 1) or far (2..N)
                slack_cols[k * n : (k + 1) * n, group : group + n] = np.eye(n)
            term_cols[:, 2 * n] = 1.0
        upper = np.hstack([rows_d, -slack_cols])
        lower = np.hstack([rows_d, slack_cols])
        term = np.hstack([hf @ g[-n:], -term_cols])
        blocks = [upper, lower, term]
        nf = 0
        if self.tube_rows is not None:
            d_rows = np.asarray(self.tube_rows[0], float)
            nf = d_rows.shape[0]
            f_block = np.zeros((nf, self.n_vars))
            f_block[:, nd : nd + n] = -d_rows
            blocks.append(f_block)
        self.a_general = np.vstack(blocks)
        self.n_general = self.a_general.shape[0]
        self.n_state_rows, self.n_terminal, self.n_tube_rows = ns, nt, nf
        # the given dz0's contribution to each general row (moved to the bounds)
        self._free_rows = phi[first * n :] if not free_initial else np.zeros((ns, n))
        self._term_of_x = hf @ phi[-n:] if not free_initial else np.zeros((nt, n))
        # which sides are finite, by structure: [simple bounds; general rows]
        has_lo = np.ones(self.n_vars + self.n_general, bool)
        has_hi = np.ones(self.n_vars + self.n_general, bool)
        has_hi[nd + nz0 : self.n_vars] = False  # s >= 0
        o = self.n_vars
        has_lo[o : o + ns] = False  # upper state rows
        has_hi[o + ns : o + 2 * ns] = False  # lower state rows
        has_lo[o + 2 * ns :] = False  # terminal and tube rows
        self.has_lo, self.has_hi = has_lo, has_hi
        self._bounds_key: tuple | None = None

    def hard(self) -> MpcProblem:
        """The same problem with hard state and terminal constraints (no slack variables)."""
        return MpcProblem(*self._args, **self._options, soft=False)

    def slack_groups(self) -> list[np.ndarray]:
        """Indices into the general rows of the rows each slack relaxes (near group per coordinate,
        far group per coordinate, terminal rows): the multiplier sums the penalty must exceed."""
        n, ns = self.n, self.n_state_rows
        groups = []
        for near in (True, False):
            for j in range(n):
                rows = [k * n + j for k, i in enumerate(self.stages) if (i <= 1) == near]
                rows = np.array(rows, int)
                groups.append(np.concatenate([rows, ns + rows]))
        groups.append(2 * ns + np.arange(self.n_terminal))
        return groups

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """(dv, dz0 or None, s) of a condensed variable vector y."""
        nd, nz0 = self.n_dv, self.n_z0
        return y[:nd], (y[nd : nd + nz0] if nz0 else None), y[nd + nz0 :]

    def max_slack(self, y: np.ndarray) -> float:
        """Largest slack in y (scaled); 0 for the hard problem."""
        first = self.n_dv + self.n_z0
        return max(y[first:].tolist(), default=0.0)

    def initial_state(self, d: QpData, y: np.ndarray) -> np.ndarray:
        """dz_0 of the solution: the decision (free initial state) or the given one."""
        z0 = self.split(y)[1]
        return d.dz0 if z0 is None else z0

    def trajectory(self, d: QpData, y: np.ndarray) -> np.ndarray:
        """The planned dz_0..dz_N ((N + 1, n), scaled) of solution y."""
        dv = self.split(y)[0]
        dz0 = self.initial_state(d, y)
        return (self.phi @ dz0 + self.gamma @ dv).reshape(self.N + 1, self.n)

    def cost(self, d: QpData, y: np.ndarray) -> float:
        """The condensed objective 0.5 y' h y + f' y (the constant of a given dz0 left out)."""
        f, _, _ = self.condensed(d)
        return float(0.5 * y @ self.h @ y + f @ y)

    def violation(self, d: QpData, y: np.ndarray) -> float:
        """The largest violation of the condensed bounds by the variable vector y (scaled)."""
        _, lo, hi = self.condensed(d)
        rows = np.concatenate([y, self.a_general @ y])
        return float(max(np.max(lo - rows), np.max(rows - hi), 0.0))

    def condensed(self, d: QpData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Condensed data for one solve: min 0.5 y' h y + f' y s.t. lower <= [y; a_general y] <= upper.

        Returns (f, lower, upper); bounds are [simple (n_vars); general (upper state rows, lower state
        rows, terminal rows, tube rows)], a side without a bound at -BIG / +BIG (``has_lo``, ``has_hi``).
        For the same stage-bound arrays (z_lo, z_hi, v_lo, v_hi: the same objects, as a controller
        passes them every tick) f and the bounds are affine in p = [dz0; xs; us] plus hf_rhs on the
        terminal rows' upper side; the constant and matrix are built once from
        :meth:`_condensed_direct` at p = 0 and the unit vectors, so a tick costs one matrix-vector
        product (f, lower and upper stacked) and one slice addition. The three arrays returned are
        views of one fresh buffer. Data that carries its condensed form for this problem
        (``QpData.condensed``) returns that.
        """
        carried = d.condensed
        if carried is not None and carried[0] is self:
            return carried[1], carried[2], carried[3]
        key = self._bounds_key
        if key is None or not (
            d.z_lo is key[0] and d.z_hi is key[1] and d.v_lo is key[2] and d.v_hi is key[3]
        ):
            self._affine_bounds(d)
        out = self._stack0 + self._g_stack @ np.concatenate((d.dz0, d.xs, d.us))
        out[self._hf_slice] += d.hf_rhs
        nv = self.n_vars
        rows = nv + self.n_general
        return out[:nv], out[nv : nv + rows], out[nv + rows :]

    def _affine_bounds(self, d: QpData) -> None:
        n, m, nt = self.n, self.m, self.n_terminal
        sizes = (n, n, m, nt)

        def at(p: np.ndarray) -> QpData:
            parts = np.split(p, np.cumsum(sizes)[:-1])
            return QpData(parts[0], parts[1], parts[2], d.z_lo, d.z_hi, d.v_lo, d.v_hi, parts[3])

        width = sum(sizes)
        f0, lo0, hi0 = self._condensed_direct(at(np.zeros(width)))
        stack0 = np.concatenate([f0, lo0, hi0])
        g = np.zeros((len(stack0), width))
        for k in range(width):
            g[:, k] = np.concatenate(self._condensed_direct(at(np.eye(width)[k]))) - stack0
        # hf_rhs enters only the terminal rows' upper bounds, each with coefficient one: added as a
        # slice instead of 2 (n_vars + n_general) x n_terminal multiplications by zero
        start = len(f0) + len(lo0) + self.n_vars + 2 * self.n_state_rows
        hf_slice = slice(start, start + nt)
        expected = np.zeros((len(stack0), nt))
        expected[hf_slice] = np.eye(nt)
        if not np.array_equal(g[:, 2 * n + m :], expected):
            raise AssertionError("the terminal rhs enters the condensed bounds other than as designed")
        self._stack0, self._g_stack = stack0, np.ascontiguousarray(g[:, : 2 * n + m])
        self._hf_slice = hf_slice
        # the arrays themselves, kept alive: an identity check cannot then meet a reused id
        self._bounds_key = (d.z_lo, d.z_hi, d.v_lo, d.v_hi)

    def _condensed_direct(self, d: QpData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`condensed` evaluated term by term (the reference the affine form is built from)."""
        n, nd = self.n, self.n_dv
        f = self.f_const + self.f_of_x @ d.dz0
        z_lo = (d.z_lo - d.xs).ravel()
        z_hi = (d.z_hi - d.xs).ravel()
        if self.free_initial:  # stage 0 has the bounds of stage 1
            z_lo = np.concatenate([z_lo[:n], z_lo])
            z_hi = np.concatenate([z_hi[:n], z_hi])
        free = self._free_rows @ d.dz0
        ns = self.n_state_rows
        lo = np.full(self.n_vars + self.n_general, -BIG)
        hi = np.full(self.n_vars + self.n_general, BIG)
        lo[:nd] = (d.v_lo - d.us).ravel()
        hi[:nd] = (d.v_hi - d.us).ravel()
        if self.free_initial:
            lo[nd : nd + n] = d.dz0 - self.tube_box
            hi[nd : nd + n] = d.dz0 + self.tube_box
        lo[nd + self.n_z0 : self.n_vars] = 0.0
        o = self.n_vars
        hi[o : o + ns] = z_hi - free
        lo[o + ns : o + 2 * ns] = z_lo - free
        t = o + 2 * ns
        hi[t : t + self.n_terminal] = d.hf_rhs - self._term_of_x @ d.dz0
        if self.tube_rows is not None:
            d_rows, h_rows = self.tube_rows
            hi[t + self.n_terminal :] = np.asarray(h_rows) - np.asarray(d_rows) @ d.dz0
        return f, lo, hi
