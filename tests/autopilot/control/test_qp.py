"""QP back ends: DAQP (condensed), OSQP (sparse, warm) and Clarabel give the same first move."""

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.qp.problem import SLACK_TOL, QpData
from autopilot.control.registry import BACKENDS, VARIANTS
from autopilot.control.trmpc import AxisMpc


def lane_states(ax, rng, count):
    """Deviations from 0.6 of the tightened box, plus a few pushed to where constraints bind."""
    xs = [rng.uniform(-0.6, 0.6, size=len(ax.z_max)) * ax.z_max for _ in range(count)]
    xs += [0.95 * ax.z_max * np.sign(rng.standard_normal(len(ax.z_max))) for _ in range(count // 4)]
    return xs


def _feasible_with_margin(mpc: AxisMpc, x: np.ndarray, margin: float) -> bool:
    """True if the hard QP from deviation x (target 0) stays feasible with every bound tightened by
    ``margin`` (scaled units: a fraction of each constraint's half-range): the soft QP needs no slack."""
    zero_x, zero_u = np.zeros(len(mpc.dx)), np.zeros(len(mpc.du))
    data = QpData(
        dz0=x / mpc.dx,
        xs=zero_x,
        us=zero_u,
        z_lo=mpc.z_lo + margin,
        z_hi=mpc.z_hi - margin,
        v_lo=mpc.v_lo + margin,
        v_hi=mpc.v_hi - margin,
        hf_rhs=mpc.terminal_rhs(zero_x, zero_u) - margin,
    )
    res = type(mpc.backend)(mpc.prob).solve(data)
    return res.dv is not None and mpc.prob.max_slack(res.dv) <= SLACK_TOL


@pytest.mark.parametrize("weights", ["default", "paper"])
@pytest.mark.parametrize("axis", ["lon", "lat"])
def test_backends_agree_on_first_move(weights, axis):
    """All three agree on hard-feasible QPs (1e-4, OSQP 5e-4) and on those that need slack (1e-3). With the
    Table I weights sparse OSQP often stops at its iteration cap, and with any weights it may on a
    QP that needs slack (the L1 penalty's dual is 1e3 times the cost's scale, which ADMM converges to
    slowly) or lies within 1 % of needing it; it must then report failure, never a wrong move, and
    the condensed solvers must still agree."""
    art = load(weights=weights)
    ax = getattr(art, axis)
    mpcs = {b: AxisMpc(ax, VARIANTS["paper"], BACKENDS[b]) for b in ("daqp", "osqp", "clarabel")}
    rng = np.random.default_rng(3)
    xs_t, us_t = np.zeros(len(ax.z_max)), np.zeros(len(ax.v_max))
    active = compared = 0
    # 200: under the Table I lateral weights (R = 1e6) only about 1 % of these states drive the aileron
    # to its bound, and the comparison must include some that do
    for x in lane_states(ax, rng, 200):
        moves = {}
        for name, mpc in mpcs.items():
            u, ok, _ = mpc.control(x, xs_t, us_t)
            moves[name] = (u, ok)
        assert moves["daqp"][1] == moves["clarabel"][1], moves
        if weights == "default" and _feasible_with_margin(mpcs["daqp"], x, 0.01):
            # OSQP (first order) may stall only on a QP at the edge of hard feasibility
            assert moves["osqp"][1] == moves["daqp"][1], moves
        assert moves["daqp"][1], x  # the soft QP is feasible from every state
        compared += 1
        ref = moves["daqp"][0]
        active += bool(np.any(np.isclose(ref, ax.v_max, atol=1e-6) | np.isclose(ref, ax.v_min, atol=1e-6)))
        # A QP that needs slack has an objective of order rho * s (1e5 and more): a solver's relative
        # accuracy of 1e-6 on it moves the first input by up to about 1e-3 of its range. OSQP's
        # residuals are relative to the largest term, the slack's dual (rho) even when s = 0, so its
        # moves are within 5e-4 on hard-feasible QPs (Clarabel's interior point within 1e-4).
        hard = _feasible_with_margin(mpcs["daqp"], x, 0.0)
        for name in ("osqp", "clarabel"):
            tol = (5e-4 if name == "osqp" else 1e-4) if hard else 1e-3
            if moves[name][1]:
                assert np.max(np.abs(moves[name][0] - ref)) <= tol, (name, x, moves[name][0], ref)
    assert compared >= 5
    assert active >= 1, "no sample had an active input constraint"


def test_a_state_far_outside_x_is_counted_and_planned_from_its_projection_onto_z():
    from autopilot.control.api import Setpoint, VehicleState
    from autopilot.control.factory import make_controller

    c = make_controller("trmpc")
    trim = c.artifact.trim
    # alpha far outside its box and a huge roll rate
    s = VehicleState(
        0.0,
        0,
        0,
        100,
        (13.5, 0, 0),
        0.5,
        trim.theta_rad,
        0,
        6.0,
        2.0,
        0,
        13.5,
        trim.u_mps,
        9.0,
        trim.w_mps,
        trim.alpha_rad + 0.4,
        0,
        0,
    )
    cmd = c.step(s, Setpoint(13.5, 100, 0.0))
    assert c.status.qp_solves == 2 and c.status.qp_fallbacks == 0
    lon, lat = c.status.axes["lon"], c.status.axes["lat"]
    assert lon.x_violations == lat.x_violations == 1
    # the plan starts from x projected onto Z: the longitudinal hard QP is feasible from there; the
    # lateral one is not (no plan within Z brings the roll rate's effect back), so it needs slack,
    # is counted, and flies the LQR law
    assert lon.soft_ticks == 0 and lat.soft_ticks == 1
    assert abs(cmd.elevon_right_rad) <= np.radians(25) and abs(cmd.elevon_left_rad) <= np.radians(25)
    assert 0.0 <= cmd.throttle <= 1.0
