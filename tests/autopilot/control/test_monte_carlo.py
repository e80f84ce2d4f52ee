"""200 seeded runs on the nonlinear plant with the paper's additive W noise and +-10 % spread of
airspeed, mass and inertia: zero surface-limit violations, zero unhandled QP failures, and the tube
containment rate (x - z inside the box hull of F at each MPC tick) reported."""

import math

import numpy as np

from autopilot.control.factory import make_controller
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude

RUNS = 200
SECONDS = 12.0


def test_two_hundred_seeded_runs(record_property):
    af = load_airframe("mh850")
    ctrl = make_controller("trmpc", variant="mayne")
    rng = np.random.default_rng(2024)
    clips = fallbacks = solves = ticks = contained = 0
    worst_surface = 0.0
    for seed in range(RUNS):
        ctrl.reset()
        plant = Plant(af, PlantConfig(seed=seed, disturbance="paper", spread=0.1))
        # a seeded manoeuvre per run: altitude, airspeed and roll references around trim
        dh, dv, phi = rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))
        log = fly_attitude(ctrl, plant, SECONDS, 13.5 + dv, 100.0 + dh, phi)
        clips += ctrl.surface_clips
        fallbacks += ctrl.status.qp_fallbacks
        solves += ctrl.status.qp_solves
        worst_surface = max(worst_surface, float(log["surface_raw"].max()))
        for axis in (ctrl.lon, ctrl.lat):
            ticks += axis.stats.ticks
            contained += axis.stats.contained
    rate = contained / ticks
    record_property("tube_containment_rate", rate)
    record_property("qp_fallbacks", fallbacks)
    print(
        f"\n{RUNS} runs: {solves} QPs, {fallbacks} fallbacks, tube containment {100 * rate:.1f} %, "
        f"max surface {math.degrees(worst_surface):.1f} deg"
    )
    assert clips == 0 and worst_surface <= math.radians(25) + 1e-12
    assert solves == RUNS * 2 * int(SECONDS / 0.1)
    # every QP failure was handled by the fallback law (none raised); they must stay rare
    assert fallbacks <= 0.01 * solves
