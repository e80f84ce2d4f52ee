"""Closed loop on the nonlinear plant, in-process (no MAVLink), for every TRMPC variant and baseline:
altitude, airspeed and roll steps from trim settle to a 2 % band without a constraint violation."""

import math

import numpy as np
import pytest

from autopilot.control.factory import make_controller
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude, settling_time

AIRFRAME = load_airframe("mh850")
CONTROLLERS = [
    ("pid", {}),
    ("lqr", {}),
    ("trmpc", {"variant": "mayne"}),
    ("trmpc", {"variant": "chisci"}),
    ("trmpc", {"variant": "paper"}),
]
# (name, airspeed ref, altitude ref, roll ref, logged output, target, step size, settle within s)
STEPS = [
    ("altitude +10 m", 13.5, 110.0, 0.0, "altitude", 110.0, 10.0, 20.0),
    ("airspeed +1 m/s", 14.5, 100.0, 0.0, "airspeed", 14.5, 1.0, 20.0),
    ("roll 20 deg", 13.5, 100.0, math.radians(20), "roll", math.radians(20), math.radians(20), 20.0),
]


IDS = [k + "-" + kw.get("variant", "") for k, kw in CONTROLLERS]


@pytest.mark.parametrize("kind, kw", CONTROLLERS, ids=IDS)
@pytest.mark.parametrize("step", STEPS, ids=[s[0] for s in STEPS])
def test_step_settles_within_2_percent_without_violation(kind, kw, step):
    name, v_ref, h_ref, phi_ref, key, target, size, settle_max = step
    ctrl = make_controller(kind, **kw)
    plant = Plant(AIRFRAME, PlantConfig(seed=1))
    log = fly_attitude(ctrl, plant, 40.0, v_ref, h_ref, phi_ref)
    ts = settling_time(log["t"], log[key], target, 0.02 * size)
    assert ts <= settle_max, f"{name}: settles at {ts} s, final {log[key][-1]}"
    # constraints: every commanded surface within +-25 deg before clipping, throttle in range, states in X
    assert ctrl.surface_clips == 0 and np.all(log["surface_raw"] <= math.radians(25) + 1e-12)
    assert np.all((log["throttle"] >= 0) & (log["throttle"] <= 1))
    art = ctrl.artifact
    if art.lon is not None:
        assert np.all(np.abs(log["x_lon"]) <= art.lon.x_max[:4]), np.abs(log["x_lon"]).max(axis=0)
        assert np.all(np.abs(log["x_lat"]) <= art.lat.x_max), np.abs(log["x_lat"]).max(axis=0)
    assert ctrl.status.qp_fallbacks == 0
