"""Soft state constraints with an exact penalty (qp/problem.py) and Mayne, Seron & Rakovic's free
initial state: where the hard QP is feasible the soft QP returns its solution with zero slack
(the penalty exceeds the multiplier sums the exactness theorem asks for); from any state the soft
QP solves; mayne's z0 meets x - z0 in F and costs no more than z0 = x."""

import daqp
import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.qp.problem import FEASIBILITY_TOL, SLACK_TOL
from autopilot.control.registry import BACKENDS, VARIANTS
from autopilot.control.trmpc import INITIAL_STATE_WEIGHT, AxisMpc, tube_rows


def _states(ax, rng, count, reach):
    """Deviations uniformly within ``reach`` of X, per state."""
    return [rng.uniform(-reach, reach, size=len(ax.x_max)) * ax.x_max for _ in range(count)]


def _hard_solution(prob, data):
    """(y, multipliers of the general rows) of the hard QP by DAQP's exact active set, or None."""
    hard = prob.hard()
    f, lo, hi = hard.condensed(data)
    sense = np.zeros(len(lo), dtype=np.int32)
    y, _, flag, info = daqp.solve(hard.h, f, hard.a_general, hi, lo, sense)
    if flag <= 0:
        return None
    return np.asarray(y), np.abs(np.asarray(info["lam"]))[hard.n_vars :]


@pytest.mark.parametrize("weights", ["default", "paper"])
@pytest.mark.parametrize("axis", ["lon", "lat"])
@pytest.mark.parametrize("variant", ["mayne", "chisci", "paper"])
def test_the_soft_qp_is_the_hard_one_where_that_is_feasible(weights, axis, variant):
    """Exactness: rho above every slack group's multiplier sum, the same solution, no slack."""
    ax = getattr(load(weights=weights), axis)
    mpc = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"])
    prob = mpc.prob
    groups = prob.slack_groups()
    zero_x, zero_u = np.zeros(len(ax.x_max)), np.zeros(len(ax.u_max))
    rng = np.random.default_rng(7)
    hard_feasible = worst_ratio = 0
    for x in _states(ax, rng, 60, 0.3) + _states(ax, rng, 60, 1.0):
        data = mpc._data(x, zero_x, zero_u)
        soft = mpc.backend.solve(data)
        assert soft.dv is not None, x  # the soft QP solves from every state
        hard = _hard_solution(prob, data)
        if hard is None:
            continue
        hard_feasible += 1
        y_hard, lam = hard
        sums = [float(np.sum(lam[g])) for g in groups]
        worst_ratio = max(worst_ratio, max(sums) / prob.penalty)
        assert max(sums) < prob.penalty, (x, max(sums), prob.penalty)
        assert prob.max_slack(soft.dv) <= SLACK_TOL, x
        # the same plan; both come from DAQP's exact active set, so only rounding separates them
        n_d = prob.n_dv + prob.n_z0
        np.testing.assert_allclose(soft.dv[:n_d], y_hard[:n_d], atol=1e-6)
    assert hard_feasible >= 40
    print(
        f"{weights} {axis} {variant}: {hard_feasible} hard-feasible, "
        f"largest multiplier sum / rho {worst_ratio:.3g}"
    )


@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_every_backend_solves_from_outside_x_and_clarabel_agrees(axis):
    """States up to 1.5 times X: the hard QP has no solution, the soft one has, and DAQP and Clarabel
    agree on its optimal cost (relative 1e-7, absolute 1e-9 rho: Clarabel's gap tolerance is 1e-9 of
    a problem whose largest cost coefficient is the penalty rho) with Clarabel's
    answer within FEASIBILITY_TOL of the bounds. The moves themselves are compared to 1e-2 only: the
    objective is of order rho * s there (1e6), so a relative 1e-9 leaves 1e-3 of cost, which a
    direction of small curvature turns into a few 1e-3 of input."""
    ax = getattr(load(), axis)
    mpcs = {b: AxisMpc(ax, VARIANTS["mayne"], BACKENDS[b]) for b in ("daqp", "clarabel")}
    zero_x, zero_u = np.zeros(len(ax.x_max)), np.zeros(len(ax.u_max))
    rng = np.random.default_rng(8)
    slack_used = 0
    for x in _states(ax, rng, 40, 1.5):
        data = mpcs["daqp"]._data(x, zero_x, zero_u)
        ref = mpcs["daqp"].backend.solve(data)
        other = mpcs["clarabel"].backend.solve(data)
        assert ref.dv is not None and other.dv is not None, x
        slack_used += mpcs["daqp"].prob.max_slack(ref.dv) > SLACK_TOL
        prob = mpcs["daqp"].prob
        c_ref, c_other = prob.cost(data, ref.dv), prob.cost(data, other.dv)
        assert abs(c_ref - c_other) <= 1e-7 * abs(c_ref) + 1e-9 * prob.penalty, (x, c_ref, c_other)
        assert prob.violation(data, other.dv) <= FEASIBILITY_TOL, x
        assert np.max(np.abs(ref.dv0 - other.dv0)) <= 1e-2, x
    assert slack_used >= 10


@pytest.mark.parametrize("weights", ["default", "paper"])
@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_mayne_chooses_z0_in_the_tube_and_costs_no_more_than_z0_at_x(weights, axis):
    """x - z0 in F (box hull, the design's rows if any, and the |K e| <= h_KF rows), and since z0 = x
    is one choice, the optimum (penalty included) costs no more than the plan of the QP that starts
    at x (variant paper: the same constant tightening) wherever that plan needs no slack."""
    ax = getattr(load(weights=weights), axis)
    mayne = AxisMpc(ax, VARIANTS["mayne"], BACKENDS["daqp"])
    fixed = AxisMpc(ax, VARIANTS["paper"], BACKENDS["daqp"])
    d_rows, h_rows = tube_rows(ax)
    zero_x, zero_u = np.zeros(len(ax.x_max)), np.zeros(len(ax.u_max))
    rng = np.random.default_rng(9)
    moved = compared = 0
    for x in _states(ax, rng, 40, 0.5):
        data = mayne._data(x, zero_x, zero_u)
        res = mayne.backend.solve(data)
        z0 = mayne.prob.initial_state(data, res.dv) * mayne.dx
        e = x - z0
        # DAQP meets its constraints to its primal tolerance 1e-6 in the QP's own row scaling; in
        # condensed units (e / dx) the box has been seen 5.7e-6 over (alpha, Table I weights, a fresh
        # install, with a tube row over by the same), so both are checked to 10x the tolerance
        assert np.all(np.abs(e) <= ax.f_support + 10 * FEASIBILITY_TOL * mayne.dx), x
        assert np.all(d_rows @ e <= h_rows + 10 * FEASIBILITY_TOL), x
        moved += bool(np.max(np.abs(e) / ax.f_support) > 0.5)
        ref = fixed.backend.solve(fixed._data(x, zero_x, zero_u))
        if fixed.prob.max_slack(ref.dv) > SLACK_TOL:
            continue  # its plan is then not one mayne's QP could choose at zero slack
        compared += 1
        traj_m = mayne.prob.trajectory(data, res.dv)
        traj_f = fixed.prob.trajectory(fixed._data(x, zero_x, zero_u), ref.dv)
        cost_m, cost_f = _stage_cost(mayne, traj_m, res.dv), _stage_cost(fixed, traj_f, ref.dv)
        assert cost_m <= cost_f * (1 + 1e-9) + 1e-9, (x, cost_m, cost_f)
    assert moved >= 10, "z0 hardly used its freedom"
    assert compared >= 10


def _stage_cost(mpc, traj, y):
    """sum_{i<N} z_i' Q z_i + v_i' R v_i + z_N' P z_N of a plan (scaled), stage 0 included, plus the
    slack penalty sum rho s + eps s^2."""
    prob = mpc.prob
    dv, _, slack = prob.split(y)
    cost = sum(z @ prob.q @ z for z in traj[:-1]) + traj[-1] @ prob.p @ traj[-1]
    cost += sum(v @ prob.r @ v for v in dv.reshape(prob.N, prob.m))
    return float(cost + prob.penalty * slack.sum() + prob.slack_weight * slack @ slack)


@pytest.mark.parametrize("variant", ["mayne", "chisci", "paper"])
def test_the_cached_affine_bounds_are_the_bounds_term_by_term(variant):
    """condensed() evaluates the bounds as an affine map built once; it equals the direct formula
    (to rounding), with the one-sided rows at +-BIG in both."""
    rng = np.random.default_rng(10)
    for axis in ("lon", "lat"):
        ax = getattr(load(), axis)
        mpc = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"])
        for x in _states(ax, rng, 10, 1.2):
            xs = rng.uniform(-0.2, 0.2, len(ax.x_max)) * ax.z_max
            us = rng.uniform(-0.1, 0.1, len(ax.u_max))
            data = mpc._data(x, xs, us)
            for cached, direct in zip(
                mpc.prob.condensed(data), mpc.prob._condensed_direct(data), strict=True
            ):
                finite = np.abs(direct) < 1e19
                np.testing.assert_array_equal(np.abs(cached) < 1e19, finite)
                np.testing.assert_allclose(cached[finite], direct[finite], rtol=0, atol=1e-12)


@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_mayne_with_its_initial_state_weight_is_exact_and_the_backends_agree(axis):
    """With the cost INITIAL_STATE_WEIGHT (z0 - x)' P (z0 - x) the flight uses on the shipped design:
    the soft QP is the hard one where that is feasible (the penalty still exceeds every multiplier
    sum), x - z0 stays in the tube, z0 sits closer to x than without the weight, and Clarabel and
    OSQP (which builds its own sparse cost) find DAQP's first move. OSQP's ADMM stalls on a few of
    these longitudinal QPs with or without the weight (3 of 40 on the version-4 design): its answers
    are compared where it returns one, and its failures counted."""
    ax = getattr(load(), axis)
    weighted = {
        b: AxisMpc(ax, VARIANTS["mayne"], BACKENDS[b], INITIAL_STATE_WEIGHT)
        for b in ("daqp", "osqp", "clarabel")
    }
    plain = AxisMpc(ax, VARIANTS["mayne"], BACKENDS["daqp"])
    prob = weighted["daqp"].prob
    groups = prob.slack_groups()
    zero_x, zero_u = np.zeros(len(ax.x_max)), np.zeros(len(ax.u_max))
    rng = np.random.default_rng(12)
    hard_feasible = closer = osqp_failures = 0
    for x in _states(ax, rng, 40, 0.5):
        mpc = weighted["daqp"]
        data = mpc._data(x, zero_x, zero_u)
        res = mpc.backend.solve(data)
        assert res.dv is not None, x
        e = x - prob.initial_state(data, res.dv) * mpc.dx
        assert np.all(np.abs(e) <= ax.f_support + FEASIBILITY_TOL * mpc.dx), x
        free = plain.backend.solve(plain._data(x, zero_x, zero_u))
        e_free = x - plain.prob.initial_state(data, free.dv) * plain.dx
        closer += bool(np.max(np.abs(e) / ax.f_support) <= np.max(np.abs(e_free) / ax.f_support) + 1e-9)
        for other in ("osqp", "clarabel"):
            got = weighted[other].backend.solve(data)
            if got.dv0 is None and other == "osqp":
                osqp_failures += 1
                continue
            assert got.dv0 is not None, (other, x)
            assert np.max(np.abs(got.dv0 - res.dv0)) <= 1e-3, (other, x, got.dv0, res.dv0)
        hard = _hard_solution(prob, data)
        if hard is None:
            continue
        hard_feasible += 1
        y_hard, lam = hard
        assert max(float(np.sum(lam[g])) for g in groups) < prob.penalty, x
        assert prob.max_slack(res.dv) <= SLACK_TOL, x
        np.testing.assert_allclose(
            res.dv[: prob.n_dv + prob.n_z0], y_hard[: prob.n_dv + prob.n_z0], atol=1e-6
        )
    assert hard_feasible >= 20
    assert closer == 40
    assert osqp_failures <= 4
