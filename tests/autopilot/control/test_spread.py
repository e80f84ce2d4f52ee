"""The spread an additive-W tube certifies: the lumped model-error bound over the tightened boxes,
checked against a hand-computed case and against sampled points, and the shipped design's figure."""

import numpy as np

from autopilot.control.artifact import load
from autopilot.control.design.spread import certified_spread, lumped_bound


def test_lumped_bound_is_the_worst_case_over_the_boxes():
    rng = np.random.default_rng(3)
    a0, b0 = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    a1, b1 = a0 + 0.1 * rng.normal(size=(3, 3)), b0 + 0.1 * rng.normal(size=(3, 2))
    z_half, v_half = np.array([1.0, 2.0, 0.5]), np.array([0.3, 0.7])
    bound = lumped_bound((a0, b0), (a1, b1), z_half, v_half)
    samples = rng.uniform(-1, 1, size=(5000, 5))
    z, v = samples[:, :3] * z_half, samples[:, 3:] * v_half
    err = np.abs(z @ (a1 - a0).T + v @ (b1 - b0).T)
    assert np.all(err <= bound + 1e-12)
    # the bound is attained at a vertex of the boxes
    corner_z, corner_v = np.sign(a1 - a0)[0] * z_half, np.sign(b1 - b0)[0] * v_half
    assert abs(((a1 - a0) @ corner_z + (b1 - b0) @ corner_v)[0] - bound[0]) < 1e-12


def test_certified_spread_scales_w_over_the_bound():
    a0, b0 = np.eye(2), np.ones((2, 1))
    # at +-10 % the error bound is 0.2 (state 0) and 0.05 (state 1); W = 0.01 covers 1/20 and 1/5 of it
    vertices = {0.1: (a0 + np.diag([0.2, 0.0]), b0 + np.array([[0.0], [0.05]])), -0.1: (a0, b0)}
    s = certified_spread((a0, b0), vertices, np.ones(2), np.ones(1), np.array([0.01, 0.01]))
    assert np.isclose(s, 0.1 * 0.01 / 0.2)


def test_the_shipped_design_reports_the_gap_to_ten_percent():
    art = load()
    for axis in ("lon", "lat"):
        spread = art.summary[axis]["certified_spread_pct"]
        assert set(spread) == {"V", "m", "J"}
        # the paper's W (1e-6 entries) covers almost none of a +-10 % model error
        assert all(0.0 < v < 10.0 for v in spread.values())
