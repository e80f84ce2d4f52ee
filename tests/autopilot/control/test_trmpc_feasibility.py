"""Infeasibility handling of the TRMPC: the altitude error the QP sees stays in the window the hard
QP is feasible from, a failed solve flies the shifted previous plan with the tube law (never a law
that moves further than that plan), and the paper's weights fly seeded altitude steps with no
fallback and no tick that needs slack."""

import math

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from autopilot.control.qp.problem import SLACK_TOL
from autopilot.control.trmpc import ALTITUDE_WINDOW_FRACTION, H_INDEX
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude


def _feasible(mpc, h: float) -> bool:
    """The hard QP from h~ = h (m) at the zero target is feasible: the soft one needs no slack."""
    zero_x, zero_u = np.zeros(mpc.prob.n), np.zeros(mpc.prob.m)
    x = np.zeros(mpc.prob.n)
    x[H_INDEX] = h
    res = type(mpc.backend)(mpc.prob).solve(mpc._data(x, zero_x, zero_u))
    assert res.dv is not None  # the soft QP always solves
    return mpc.prob.max_slack(res.dv) <= SLACK_TOL


@pytest.mark.parametrize("weights", ["default", "paper"])
def test_the_altitude_clip_is_inside_the_feasible_window(weights):
    ctrl = make_controller("trmpc", weights=weights)
    lon = ctrl.lon
    window = lon.feasible_offset(H_INDEX, float(lon.axis.z_max[H_INDEX]))
    assert ctrl.tracking.h_clip <= ALTITUDE_WINDOW_FRACTION * window + 1e-12
    assert _feasible(lon, window) and _feasible(lon, -window)
    assert not (_feasible(lon, 1.01 * window) and _feasible(lon, -1.01 * window))


def _starve(mpc) -> None:
    """One ADMM iteration per solve: OSQP then really fails (not a stub), as a solver can in flight."""
    for part in (mpc.backend.hard, mpc.backend.soft):
        part.solver.update_settings(max_iter=1, polishing=False)


@pytest.mark.parametrize("variant", ["mayne", "paper"])
def test_a_failed_solve_flies_the_shifted_plan_with_the_tube_law(variant):
    ctrl = make_controller("trmpc", variant=variant, backend="osqp")
    lon, ax = ctrl.lon, ctrl.lon.axis
    xs, us = np.zeros(5), np.zeros(2)
    x0 = np.array([0.1, 0.0, 0.0, 0.0, 1.0])
    lon.control(x0, xs, us)
    assert lon.figures.fallbacks == 0
    data, y, _, _ = lon._plan
    plan_z = lon.prob.trajectory(data, y) * lon.dx
    plan_v = lon.prob.split(y)[0].reshape(lon.prob.N, 2) * lon.du
    _starve(lon)
    x1 = plan_z[1] + np.array([0.01, 0.0005, 0.001, 0.002, 0.05])
    u, solved, _ = lon.control(x1, xs, us)
    assert not solved and lon.figures.fallbacks == 1
    expected = np.clip(plan_v[1] + ax.k_tube @ (x1 - plan_z[1]), ax.u_min, ax.u_max)
    np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-12)
    # the plan's next nominal is the prediction the next tick's containment is measured against
    np.testing.assert_allclose(lon.z_pred, plan_z[2], rtol=1e-9, atol=1e-12)
    # the plan runs out after N stages and the terminal law on its nominal continues it
    for _ in range(lon.prob.N + 3):
        u, solved, _ = lon.control(lon.z_pred, xs, us)
        assert not solved and np.all(u <= ax.u_max) and np.all(u >= ax.u_min)
    assert lon.figures.fallbacks == lon.prob.N + 4


def test_a_state_that_is_not_a_number_flies_the_plan_without_feedback():
    ctrl = make_controller("trmpc", variant="mayne")
    lon = ctrl.lon
    xs, us = np.zeros(5), np.zeros(2)
    lon.control(np.array([0.1, 0.0, 0.0, 0.0, 1.0]), xs, us)
    data, y, _, _ = lon._plan
    plan_v = lon.prob.split(y)[0].reshape(lon.prob.N, 2) * lon.du
    u, solved, _ = lon.control(np.array([np.nan, 0.0, 0.0, 0.0, 1.0]), xs, us)
    assert not solved and lon.figures.fallbacks == 1
    np.testing.assert_allclose(u, np.clip(plan_v[1], lon.axis.u_min, lon.axis.u_max), rtol=1e-12)


def test_a_failure_before_any_plan_holds_trim():
    ctrl = make_controller("trmpc", variant="paper")
    u, solved, _ = ctrl.lat.control(np.array([np.nan, 0.0, 0.0, 0.0]), np.zeros(4), np.zeros(1))
    assert not solved and ctrl.lat.figures.fallbacks == 1 and ctrl.lat.z_pred is None
    np.testing.assert_array_equal(u, np.zeros(1))


def test_paper_weights_fly_altitude_steps_without_an_infeasible_qp():
    ctrl = make_controller("trmpc", variant="mayne", weights="paper")
    rng = np.random.default_rng(2024)
    af = load_airframe("mh850")
    soft = outside = 0
    for seed in range(20):
        ctrl.reset()
        plant = Plant(af, PlantConfig(seed=seed, disturbance="paper", spread=0.1))
        dh, dv, phi = rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))
        fly_attitude(ctrl, plant, 12.0, 13.5 + dv, 100.0 + dh, phi)
        assert ctrl.status.qp_fallbacks == 0, seed
        assert ctrl.status.qp_solves == 2 * 120
        soft += sum(f.soft_ticks for f in ctrl.status.axes.values())
        outside += sum(f.x_violations for f in ctrl.status.axes.values())
    # a tick needs slack only where the state left X (the spread and W, not the reference steps)
    assert soft <= outside, (soft, outside)
