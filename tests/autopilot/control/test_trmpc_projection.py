"""What the TRMPC does with a state outside X (trmpc.AxisMpc.control): it plans from the state's
projection onto Z and still counts the violation; a tick whose hard QP is infeasible flies the
design's LQR law on the measured state."""

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.qp.problem import SLACK_TOL
from autopilot.control.registry import BACKENDS, VARIANTS
from autopilot.control.trmpc import AxisMpc


def _spied(ax, variant):
    mpc = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"])
    seen = []
    solve = mpc.backend.solve
    mpc.backend.solve = lambda data: seen.append((data, solve(data))) or seen[-1][1]
    return mpc, seen


@pytest.mark.parametrize("variant", ["mayne", "chisci", "paper"])
@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_a_state_outside_x_is_planned_from_its_projection(variant, axis):
    rng = np.random.default_rng(3)
    ax = getattr(load(), axis)
    for _ in range(10):
        outside, seen_out = _spied(ax, variant)
        inside, seen_in = _spied(ax, variant)
        x = rng.uniform(-3.0, 3.0, len(ax.x_max)) * ax.x_max
        x[0] = 2.0 * ax.x_max[0]  # at least one coordinate outside X
        xs = rng.uniform(-0.2, 0.2, len(ax.x_max)) * ax.z_max
        us = np.zeros(len(ax.u_max))
        _, solved, _ = outside.control(x, xs, us)
        inside.control(np.clip(x, ax.z_min, ax.z_max), xs, us)
        assert solved
        np.testing.assert_allclose(seen_out[-1][0].dz0, seen_in[-1][0].dz0, rtol=0, atol=1e-12)
        assert outside.figures.x_violations == 1 and inside.figures.x_violations == 0


@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_a_tick_whose_hard_qp_is_infeasible_flies_the_lqr_law(axis):
    rng = np.random.default_rng(5)
    ax = getattr(load(), axis)
    soft = hard = 0
    for _ in range(40):
        mpc, seen = _spied(ax, "mayne")
        x = rng.uniform(-1.5, 1.5, len(ax.x_max)) * ax.x_max
        xs = rng.uniform(-0.2, 0.2, len(ax.x_max)) * ax.z_max
        us = np.zeros(len(ax.u_max))
        u, solved, _ = mpc.control(x, xs, us)
        assert solved
        lqr = np.clip(us + ax.k_lqr @ (x - xs), ax.u_min, ax.u_max)
        if mpc.prob.max_slack(seen[-1][1].dv) > SLACK_TOL:
            soft += 1
            np.testing.assert_allclose(u, lqr, rtol=0, atol=1e-12)
        else:
            hard += 1
    assert soft and hard  # both kinds of tick were drawn
