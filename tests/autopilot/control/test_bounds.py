"""autopilot/control/bounds.py: the PID's and LQR's X and U counts are what an independent check of
the flown states finds, at the MPC's rate, and they are never a tube figure."""

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.bounds import BoxCounter
from autopilot.control.factory import make_controller
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude, to_state

#: altitude steps (m) hard enough that the PID's pitch transient leaves the box X
STEPS_M = (-8.0, 8.0, -6.0)


@pytest.mark.parametrize("kind", ["pid", "lqr", "trmpc"])
def test_x_violations_match_an_independent_count_of_the_flown_states(kind):
    ctrl = make_controller(kind)
    lon, lat = ctrl.artifact.lon, ctrl.artifact.lat
    counted = flown = 0
    for seed, dh in enumerate(STEPS_M):
        ctrl.reset()
        plant = Plant(load_airframe("mh850"), PlantConfig(seed=seed, disturbance="paper", spread=0.1))
        trim = ctrl.artifact.trim
        log = fly_attitude(ctrl, plant, 8.0, trim.airspeed_mps - 1.0, 100.0 + dh, math.radians(20))
        # the MPC's rate: the first board tick and every second one after (0.05 s board, 0.1 s MPC)
        x_lon, x_lat = log["x_lon"][::2], log["x_lat"][::2]
        outside_lon = np.any(np.abs(x_lon) > lon.x_max[:4], axis=1)
        outside_lat = np.any(np.abs(x_lat) > lat.x_max, axis=1)
        figs = ctrl.status.axes
        assert figs["lon"].ticks == len(x_lon) and figs["lat"].ticks == len(x_lat)
        assert figs["lon"].x_violations == int(outside_lon.sum())
        assert figs["lat"].x_violations == int(outside_lat.sum())
        counted += figs["lon"].x_violations + figs["lat"].x_violations
        flown += int(outside_lon.sum() + outside_lat.sum())
        if kind != "trmpc":
            assert figs["lon"].tube_ticks == 0 and figs["lon"].containment is None
    assert counted == flown
    if kind == "pid":
        assert counted > 0  # the check has something to find


def test_u_violations_count_the_demand_before_the_clip():
    art = load()
    counter = BoxCounter(art)
    s = to_state(Plant(load_airframe("mh850"), PlantConfig()).truth)
    t, lon = art.trim, art.lon
    counter.observe(s, t.throttle, t.elevator_rad + lon.u_max[1] + 0.01, t.aileron_rad)
    assert counter.figures["lon"].u_violations == 1 and counter.figures["lat"].u_violations == 0
    counter.observe(s, t.throttle, t.elevator_rad, t.aileron_rad)  # same time: not an MPC tick
    assert counter.figures["lon"].ticks == 1
    assert counter.figures["lon"].x_violations == 0  # at trim


def test_without_an_mpc_design_nothing_is_counted():
    art = replace(load(), lon=None, lat=None)
    counter = BoxCounter(art)
    counter.observe(to_state(Plant(load_airframe("mh850"), PlantConfig()).truth), 0.5, 0.0, 0.0)
    assert counter.figures == {}
