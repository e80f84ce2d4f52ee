"""Infeasibility handling of the TRMPC: the altitude error the QP sees stays in the window it is
feasible from, a failed QP flies the LQR law on the measured state (and claims no containment for
the next tick), and the paper's weights fly seeded altitude steps with no infeasible QP."""

import math

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from autopilot.control.qp.problem import QpData
from autopilot.control.trmpc import ALTITUDE_WINDOW_FRACTION, H_INDEX
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude


def _feasible(mpc, h: float) -> bool:
    zero_x, zero_u = np.zeros(mpc.prob.n), np.zeros(mpc.prob.m)
    dz0 = np.zeros(mpc.prob.n)
    dz0[H_INDEX] = h / mpc.dx[H_INDEX]
    data = QpData(
        dz0, zero_x, zero_u, mpc.z_lo, mpc.z_hi, mpc.v_lo, mpc.v_hi, mpc.terminal_rhs(zero_x, zero_u)
    )
    return type(mpc.backend)(mpc.prob).solve(data).dv0 is not None


@pytest.mark.parametrize("weights", ["default", "paper"])
def test_the_altitude_clip_is_inside_the_feasible_window(weights):
    ctrl = make_controller("trmpc", weights=weights)
    lon = ctrl.lon
    window = lon.feasible_offset(H_INDEX, float(lon.axis.z_max[H_INDEX]))
    assert ctrl.tracking.h_clip <= ALTITUDE_WINDOW_FRACTION * window + 1e-12
    assert _feasible(lon, window) and _feasible(lon, -window)
    assert not (_feasible(lon, 1.01 * window) and _feasible(lon, -1.01 * window))


def test_a_failed_qp_flies_the_lqr_law_on_the_measured_state():
    ctrl = make_controller("trmpc", variant="mayne", weights="paper")
    lon = ctrl.lon
    xs, us = np.zeros(5), np.zeros(2)
    lon.control(np.array([0.1, 0.0, 0.0, 0.0, 1.0]), xs, us)
    assert lon.figures.fallbacks == 0 and lon.z_pred is not None
    # far outside the feasible window: the QP is infeasible (a real solver answer, not a stub)
    x_bad = np.array([0.1, 0.0, 0.0, 0.0, 19.0])
    u, solved, _ = lon.control(x_bad, xs, us)
    assert not solved and lon.figures.fallbacks == 1
    expected = np.clip(us + lon.axis.k_lqr @ (x_bad - xs), lon.axis.u_min, lon.axis.u_max)
    np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-12)
    # no containment is claimed for the tick after a fallback, and the nominal restarts at the state
    assert lon.z_pred is None
    np.testing.assert_array_equal(lon.z, x_bad)
    ticks = lon.figures.tube_ticks
    lon.control(np.array([0.1, 0.0, 0.0, 0.0, 1.0]), xs, us)
    assert lon.figures.tube_ticks == ticks


def test_paper_weights_fly_altitude_steps_without_an_infeasible_qp():
    ctrl = make_controller("trmpc", variant="mayne", weights="paper")
    rng = np.random.default_rng(2024)
    af = load_airframe("mh850")
    for seed in range(20):
        ctrl.reset()
        plant = Plant(af, PlantConfig(seed=seed, disturbance="paper", spread=0.1))
        dh, dv, phi = rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))
        fly_attitude(ctrl, plant, 12.0, 13.5 + dv, 100.0 + dh, phi)
        assert ctrl.status.qp_fallbacks == 0, seed
        assert ctrl.status.qp_solves == 2 * 120
