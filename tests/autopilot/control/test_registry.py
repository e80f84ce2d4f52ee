"""Adding a QP back end or a controller is one register call: a dummy of each flies through
make_controller, and the registries number their entries in registration order (the parameter codes)."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import minimize

from autopilot.control.api import Setpoint, VehicleState
from autopilot.control.base import BaseController
from autopilot.control.factory import make_controller
from autopilot.control.qp.problem import BIG, FEASIBILITY_TOL, MpcProblem, QpData, QpResult
from autopilot.control.registry import BACKENDS, CONTROLLERS, VARIANTS, WEIGHTS


class SlsqpBackend:
    """The condensed QP through scipy's SLSQP: a dense solver independent of DAQP, in a few lines.

    SLSQP solves the hard QP (no slack: its line search fails on the soft QP's penalty, 1e3 times
    the cost's scale) and reports failure where that is infeasible; where it is feasible its
    solution is the soft QP's with zero slack (the exact penalty, test_qp_soft.py). The objective is
    divided by the Hessian's largest eigenvalue (the same minimiser, a cost of order one)."""

    def __init__(self, prob: MpcProblem):
        self.prob, self.hard = prob, prob.hard()
        self.rows = np.vstack([np.eye(self.hard.n_vars), self.hard.a_general])
        self.scale = 1.0 / float(np.linalg.eigvalsh(self.hard.h).max())

    def solve(self, data: QpData) -> QpResult:
        f, lo, hi = self.hard.condensed(data)
        h, f = self.hard.h * self.scale, f * self.scale
        rows, has_lo, has_hi = self.rows, lo > -BIG, hi < BIG
        res = minimize(
            lambda x: 0.5 * x @ h @ x + f @ x,
            np.zeros(len(f)),
            jac=lambda x: h @ x + f,
            method="SLSQP",
            constraints={
                "type": "ineq",
                "fun": lambda x: np.concatenate([(hi - rows @ x)[has_hi], (rows @ x - lo)[has_lo]]),
                "jac": lambda x: np.vstack([-rows[has_hi], rows[has_lo]]),
            },
            options={"ftol": 1e-12, "maxiter": 1000},
        )
        # status 8 ("positive directional derivative for linesearch") is SLSQP stopping at the
        # optimum it cannot improve on at this ftol; it counts if the point meets the bounds
        feasible = self.hard.violation(data, res.x) <= FEASIBILITY_TOL
        if not (res.success or (res.status == 8 and feasible)):
            return QpResult(None, 0.0)
        y = np.concatenate([res.x, np.zeros(self.prob.n_slack)])
        return QpResult(res.x[: self.prob.m].copy(), 0.0, y)


class TrimHold(BaseController):
    """A controller that holds trim: the smallest thing the Controller protocol accepts."""

    name = "trim-hold"

    def _inner(self, state, airspeed_ref, altitude_ref, roll_ref, dt):
        t = self.artifact.trim
        return t.throttle, t.elevator_rad, t.aileron_rad

    def _reset_inner(self):
        pass


@pytest.fixture
def dummies():
    BACKENDS.register("dummy", SlsqpBackend)
    CONTROLLERS.register("dummy", lambda artifact, **_options: TrimHold(artifact))
    try:
        yield
    finally:
        BACKENDS.unregister("dummy")
        CONTROLLERS.unregister("dummy")


def _state(trim, t: float, rng) -> VehicleState:
    """Trim plus a random disturbance of speed, attitude and rates (time t s)."""
    d = rng.uniform(-1.0, 1.0, size=6)
    return VehicleState(
        t,
        0.0,
        0.0,
        100.0 + 5.0 * d[0],
        (13.5, 0.0, 0.0),
        0.2 * d[1],
        trim.theta_rad + 0.05 * d[2],
        0.0,
        0.3 * d[3],
        0.2 * d[4],
        0.0,
        13.5 + d[5],
        trim.u_mps + d[5],
        0.0,
        trim.w_mps,
        trim.alpha_rad,
        0.0,
        0.0,
    )


def test_a_registered_backend_flies_the_trmpc_and_agrees_with_daqp(dummies):
    """Variant "paper" starts every QP from the measured state, so each tick compares one QP solve.

    Tolerance: DAQP returns the exact active-set solution (rounding only); SLSQP, stopped when the
    cost (of order 1) changes by less than ftol = 1e-10, is within about sqrt(1e-10) = 1e-5 of the
    optimum in the scaled variables (each input divided by its half-range, below 0.5 rad for the
    surfaces and 0.5 for the throttle), so each elevon (elevator +- aileron) and the throttle agree
    to 1e-5. (A tighter ftol makes SLSQP stop on "positive directional derivative" at the optimum.)"""
    ref = make_controller("trmpc", variant="paper", backend="daqp")
    dummy = make_controller("trmpc", variant="paper", backend="dummy")
    assert type(dummy.lon.backend) is SlsqpBackend and type(ref.lon.backend) is not SlsqpBackend
    # these states jump at random from tick to tick: the offset-free estimate would read the jumps as
    # a disturbance and move the targets where the hard QP SLSQP solves is infeasible
    ref.tracking.gain = dummy.tracking.gain = 0.0
    rng = np.random.default_rng(5)
    trim = ref.artifact.trim
    for tick in range(20):
        state = _state(trim, 0.1 * tick, rng)
        setpoint = Setpoint(13.5 + rng.uniform(-1, 1), 100.0 + rng.uniform(-5, 5), 0.3 * rng.uniform(-1, 1))
        a, b = ref.step(state, setpoint), dummy.step(state, setpoint)
        assert abs(a.elevon_right_rad - b.elevon_right_rad) <= 1e-5, tick
        assert abs(a.elevon_left_rad - b.elevon_left_rad) <= 1e-5, tick
        assert abs(a.throttle - b.throttle) <= 1e-5, tick
    assert ref.status.qp_solves == dummy.status.qp_solves == 40
    assert ref.status.qp_fallbacks == dummy.status.qp_fallbacks == 0


def test_a_registered_controller_is_built_by_name(dummies):
    ctrl = make_controller("dummy")
    trim = ctrl.artifact.trim
    cmd = ctrl.step(_state(trim, 0.0, np.random.default_rng(1)), Setpoint(13.5, 100.0, 0.0))
    assert cmd.throttle == trim.throttle
    assert cmd.elevon_right_rad == pytest.approx(trim.elevator_rad + trim.aileron_rad)


def test_a_registered_entry_takes_the_next_code_and_leaves_with_unregister():
    """The code a parameter stores is the registration index; a new entry appends, so the shipped
    codes (CTRL_TYPE, CTRL_VARIANT, CTRL_BACKEND, CTRL_WEIGHTS) never move."""
    assert CONTROLLERS.names == ("trmpc", "pid", "lqr")
    assert VARIANTS.names == ("mayne", "chisci", "paper")
    assert BACKENDS.names == ("daqp", "osqp", "clarabel")
    assert WEIGHTS.names == ("default", "paper")
    BACKENDS.register("dummy", SlsqpBackend)
    try:
        assert BACKENDS.code("dummy") == 3 and BACKENDS.name_of(3) == "dummy"
        assert BACKENDS.describe().endswith("3 dummy")
        assert [BACKENDS.code(n) for n in ("daqp", "osqp", "clarabel")] == [0, 1, 2]
    finally:
        BACKENDS.unregister("dummy")
    assert "dummy" not in BACKENDS and BACKENDS.names == ("daqp", "osqp", "clarabel")
    with pytest.raises(ValueError, match="unknown QP backend 'dummy'"):
        make_controller("trmpc", backend="dummy")


def test_the_parameter_table_offers_a_backend_registered_before_it_is_built():
    """autopilot.params builds CTRL_BACKEND's range and help from BACKENDS when it is imported, so a
    back end registered first (a fresh interpreter: the table is built once per process) is offered."""
    code = (
        "from autopilot.control.registry import BACKENDS\n"
        "from autopilot.control.qp.clarabel import ClarabelBackend\n"
        "BACKENDS.register('dummy', ClarabelBackend)\n"
        "from autopilot.params import SPECS\n"
        "spec = next(s for s in SPECS if s.name == 'CTRL_BACKEND')\n"
        "print(spec.low, spec.high, spec.doc)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    low, high, doc = res.stdout.split(" ", 2)
    assert (float(low), float(high)) == (0.0, 3.0) and "3 dummy" in doc
