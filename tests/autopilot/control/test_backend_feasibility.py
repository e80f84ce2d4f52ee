"""The QP back ends solve the same closed-loop QP sequence: the state constraints are soft, so every
QP is feasible and DAQP solves all of them; a stalled Clarabel answer counts when it meets the
bounds (problem.FEASIBILITY_TOL), OSQP solves the hard QP first and a stalled run gets a second one,
so the back end (nearly) does not change which QPs fall back."""

import math

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from autopilot.control.qp.problem import FEASIBILITY_TOL
from autopilot.control.registry import BACKENDS
from autopilot.control.trmpc import AxisMpc
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import to_state


def _sequence(weights: str, n_qp: int, seed: int = 11):
    """Every MPC tick's QP data of a flight with seeded reference changes (lon and lat)."""
    ctrl = make_controller("trmpc", weights=weights)
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=seed, disturbance="paper", spread=0.1))
    rng = np.random.default_rng(seed)
    seq = {"lon": [], "lat": []}
    for axis in seq:
        mpc = getattr(ctrl, axis)
        solve = mpc.backend.solve
        mpc.backend.solve = lambda data, _s=solve, _a=axis: seq[_a].append(data) or _s(data)
    k = 0
    ref = (13.5, 100.0, 0.0)
    while len(seq["lon"]) < n_qp:
        if k % 100 == 0:
            ref = (13.5 + rng.uniform(-1, 1), 100.0 + rng.uniform(-8, 8), math.radians(rng.uniform(-20, 20)))
        cmd = ctrl.step_attitude(to_state(plant.truth), *ref)
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=0.05)
        k += 1
    return ctrl, seq


@pytest.mark.parametrize("weights", ["default", "paper"])
def test_backends_solve_what_daqp_solves(weights):
    ctrl, seq = _sequence(weights, 300)
    for axis, datas in seq.items():
        design = getattr(ctrl.artifact, axis)
        ref = AxisMpc(design, ctrl.variant, BACKENDS["daqp"])
        solved = [ref.backend.solve(d).dv0 is not None for d in datas]
        assert all(solved), axis
        for name in ("osqp", "clarabel"):
            mpc = AxisMpc(design, ctrl.variant, BACKENDS[name])
            results = [mpc.backend.solve(d) for d in datas]
            agree = sum(r.dv0 is not None for r in results)
            # OSQP still stalls on a few QPs (measured: with Table I weights 2 of these 300 lon QPs
            # with the cost scaled, 48 without; with the default weights 0 or 1, by machine): a known
            # gap, bounded here so it cannot grow unseen
            osqp_allowed = len(datas) // (100 if weights == "default" else 20)
            allowed = 0 if name == "clarabel" else osqp_allowed
            assert len(datas) - agree <= allowed, (axis, name)
            for d, r in zip(datas, results, strict=True):
                if r.dv is not None:
                    # OSQP's "solved" holds its residuals to eps 1e-6 relative, not the bounds exactly
                    tol = FEASIBILITY_TOL if name == "clarabel" else 1e-4
                    assert mpc.prob.violation(d, r.dv) <= tol, (axis, name)
