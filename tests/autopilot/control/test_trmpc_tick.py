"""The TRMPC tick as two affine maps (trmpc.AxisMpc._build_tick_map): the QP data, its condensed
form and the applied input and nominal prediction equal the reference formulas they are built from
(``_data``, ``MpcProblem.condensed``, ``_apply``), for every variant, on both axes."""

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.qp.problem import SLACK_TOL, QpData
from autopilot.control.registry import BACKENDS, VARIANTS
from autopilot.control.trmpc import AxisMpc


def _close(a, b):
    """Equal to rounding, with the one-sided bounds at +-BIG in both."""
    a, b = np.asarray(a), np.asarray(b)
    finite = np.abs(b) < 1e19
    np.testing.assert_array_equal(np.abs(a) < 1e19, finite)
    np.testing.assert_allclose(a[finite], b[finite], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("variant", ["mayne", "chisci", "paper"])
@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_a_tick_is_the_reference_formulas(variant, axis):
    rng = np.random.default_rng(12)
    ax = getattr(load(), axis)
    mpc = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"])
    ref = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"])
    seen = []
    solve = mpc.backend.solve
    mpc.backend.solve = lambda data: seen.append(data) or solve(data)
    d = rng.uniform(-0.05, 0.05, len(ax.x_max)) * ax.x_max
    for _ in range(25):
        x = rng.uniform(-0.6, 0.6, len(ax.x_max)) * ax.x_max
        xs = rng.uniform(-0.2, 0.2, len(ax.x_max)) * ax.z_max
        us = rng.uniform(-0.1, 0.1, len(ax.u_max))
        u, solved, _ = mpc.control(x, xs, us, d)
        assert solved
        data = seen[-1]
        expected = ref._data(x, xs, us)
        for name in ("dz0", "xs", "us", "hf_rhs"):
            _close(getattr(data, name), getattr(expected, name))
        assert data.condensed[0] is mpc.prob
        for got, want in zip(data.condensed[1:], mpc.prob.condensed(expected), strict=True):
            _close(got, want)
        # the condensed form the data carries is what condensed() gives for it
        plain = QpData(
            *(getattr(data, k) for k in ("dz0", "xs", "us", "z_lo", "z_hi", "v_lo", "v_hi", "hf_rhs"))
        )
        for got, want in zip(mpc.prob.condensed(data), mpc.prob.condensed(plain), strict=True):
            _close(got, want)
        # another problem of the same shape (OSQP's hard one, another back end's) computes its own
        other = AxisMpc(ax, VARIANTS[variant], BACKENDS["daqp"]).prob if not seen[:-1] else None
        if other is not None:
            for got, want in zip(other.condensed(data), other.condensed(plain), strict=True):
                _close(got, want)
        y = mpc._plan[1]
        u_ref, z_ref = ref._apply(x, xs, us, expected, y)
        if mpc.prob.max_slack(y) > SLACK_TOL:  # the hard QP infeasible: the LQR law flies the tick
            u_ref = us + ax.k_lqr @ (x - xs)
        np.testing.assert_allclose(u, np.clip(u_ref, ax.u_min, ax.u_max), rtol=0, atol=1e-12)
        np.testing.assert_allclose(mpc.z_pred, z_ref + d, rtol=0, atol=1e-12)
