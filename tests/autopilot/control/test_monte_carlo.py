"""Seeded runs on the nonlinear plant, every TRMPC variant measured the same way at every MPC tick
(api.AxisFigures): tube containment x - z in the variant's own error set, X and U violations, QP
fallbacks.

What is guaranteed is asserted: at the design point (trim, the design's altitude and airframe, no
parametric spread, the paper's additive W) the tube of ``mayne`` and ``paper`` contains every
measured error, with no X or U violation and no fallback. With the +-10 % spread of airspeed, mass
and inertia the shipped tube is sized for the one-step model error measured on other seeds
(design/weights.py ``W_*_FLOWN``): there ``mayne``'s containment is asserted at >= 99.9 % per axis
with no X or U violation and no fallback (issue 11's acceptance), the other variants' is recorded;
what holds for every variant (surface travel, QPs solved, every tick measured) is asserted."""

import math

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from autopilot.control.registry import VARIANTS
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude

RUNS = 200
SECONDS = 12.0
MPC_TICKS = int(SECONDS / 0.1)


def _fly(ctrl, seed: int, spread: float, manoeuvre: tuple[float, float, float]):
    ctrl.reset()
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=seed, disturbance="paper", spread=spread))
    dh, dv, phi = manoeuvre
    trim = ctrl.artifact.trim
    return fly_attitude(ctrl, plant, SECONDS, trim.airspeed_mps + dv, 100.0 + dh, phi)


@pytest.mark.parametrize("variant", ["mayne", "paper"])
def test_the_tube_contains_the_error_at_the_design_point(variant):
    ctrl = make_controller("trmpc", variant=variant)
    for seed in range(5):
        _fly(ctrl, seed, 0.0, (0.0, 0.0, 0.0))
        assert ctrl.status.qp_fallbacks == 0
        for name, fig in ctrl.status.axes.items():
            assert fig.ticks == MPC_TICKS
            assert fig.tube_ticks == MPC_TICKS - 1, name  # every tick but the first is compared
            assert fig.contained == fig.tube_ticks, (name, fig.worst_tube_ratio)
            assert 0.0 < fig.worst_tube_ratio <= 1.0
            assert fig.x_violations == 0 and fig.u_violations == 0 and fig.resets == 0


def test_chisci_one_step_error_is_measured_not_assumed():
    """chisci claims F_1 = W for the one-step error; with a design on the paper's W (the paper's
    weight set keeps it) the nonlinear plant's model error alone exceeds its 1e-6 entries, so
    containment is well below 100 % even at the design point."""
    ctrl = make_controller("trmpc", variant="chisci", weights="paper")
    _fly(ctrl, 0, 0.0, (0.0, 0.0, 0.0))
    for fig in ctrl.status.axes.values():
        assert fig.tube_ticks == MPC_TICKS - 1
        assert fig.contained < fig.tube_ticks
        assert fig.worst_tube_ratio > 1.0


def test_two_hundred_seeded_runs_with_spread(record_property):
    rng = np.random.default_rng(2024)
    manoeuvres = [
        (rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))) for _ in range(RUNS)
    ]
    for variant in VARIANTS.names:
        ctrl = make_controller("trmpc", variant=variant)
        totals = {axis: np.zeros(6) for axis in ("lon", "lat")}
        clips = fallbacks = solves = 0
        worst_surface = 0.0
        for seed, manoeuvre in enumerate(manoeuvres):
            log = _fly(ctrl, seed, 0.1, manoeuvre)
            clips += ctrl.surface_clips
            fallbacks += ctrl.status.qp_fallbacks
            solves += ctrl.status.qp_solves
            worst_surface = max(worst_surface, float(log["surface_raw"].max()))
            for axis, f in ctrl.status.axes.items():
                assert f.ticks == MPC_TICKS
                # compared at every tick with a prediction: all but the first and those after a fallback
                assert MPC_TICKS - 1 - f.fallbacks <= f.tube_ticks <= MPC_TICKS - 1
                totals[axis] += (
                    f.tube_ticks,
                    f.contained,
                    f.x_violations,
                    f.u_violations,
                    f.fallbacks,
                    f.resets,
                )
        for axis, (tube_ticks, contained, xv, uv, fb, resets) in totals.items():
            record_property(f"{variant}_{axis}_containment", float(contained / tube_ticks))
            record_property(f"{variant}_{axis}_x_violations", int(xv))
            record_property(f"{variant}_{axis}_u_violations", int(uv))
            record_property(f"{variant}_{axis}_fallbacks", int(fb))
            print(
                f"\n{variant} {axis}: containment {100 * contained / tube_ticks:.1f} % of {int(tube_ticks)}, "
                f"X {int(xv)}, U {int(uv)}, fallbacks {int(fb)}, resets {int(resets)}"
            )
        assert clips == 0 and worst_surface <= math.radians(25) + 1e-12, variant
        assert solves == RUNS * 2 * MPC_TICKS, variant
        assert fallbacks <= 0.01 * solves, variant
        if variant == "mayne":  # the robust variant on the tube sized for the measured model error
            for axis, (tube_ticks, contained, xv, uv, fb, _) in totals.items():
                assert contained >= 0.999 * tube_ticks, (axis, contained / tube_ticks)
                assert xv == uv == fb == 0, axis
