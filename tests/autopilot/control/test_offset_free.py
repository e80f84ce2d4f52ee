"""Offset-free tracking (autopilot/control/tracking.py): the disturbance estimate and the target
calculation it enters, on the design's own linear model and in closed loop on the nonlinear plant
with a constant offset no zero-mean W covers (+10 % mass)."""

import math

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.factory import make_controller
from autopilot.control.tracking import DisturbanceEstimator, Tracking
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude, to_state

ART = load()
HALF_S = 10.0


def test_estimator_converges_to_a_constant_disturbance_of_the_linear_model():
    lon = ART.lon
    rng = np.random.default_rng(7)
    d_true = np.array([0.02, -0.001, 0.0005, -0.01, 0.003])
    est = DisturbanceEstimator(lon)
    x = np.zeros(5)
    for _ in range(200):
        u = rng.uniform(-0.02, 0.02, 2)
        x_next = lon.ad @ x + lon.bd @ u + d_true
        est.update(x, u, x_next)
        x = np.clip(x_next, -lon.x_max, lon.x_max)
    assert est.d == pytest.approx(d_true, abs=1e-9)
    assert est.updates == 200


def test_estimate_is_clipped_and_the_gain_checked():
    lat = ART.lat
    est = DisturbanceEstimator(lat, gain=1.0)
    est.update(np.zeros(4), np.zeros(1), 10 * lat.x_max)
    assert np.all(est.d <= est.limit + 1e-15) and np.all(est.d == est.limit)
    with pytest.raises(ValueError, match="gain"):
        DisturbanceEstimator(lat, gain=1.5)
    with pytest.raises(ValueError, match="gain"):
        Tracking(ART).gain = -0.1


def test_targets_are_the_steady_state_under_the_estimate():
    """[[A - I, B], [C, 0]] [x_s; u_s] = [-d; r] on both axes, for a d the estimator holds."""
    tracking = Tracking(ART)
    tracking.est_lon.d = np.array([0.01, 0.0005, -0.0003, 0.002, 0.004])
    tracking.est_lat.d = np.array([0.003, -0.001, 0.0005, 0.0001])
    plant = Plant(load_airframe("mh850"), PlantConfig())
    s = to_state(plant.truth)
    tg = tracking.targets(s, ART.trim.airspeed_mps + 0.3, s.altitude_m, math.radians(5), ART.lon.ts_s)
    lon, lat = ART.lon, ART.lat
    assert (lon.ad - np.eye(5)) @ tg.xs_lon + lon.bd @ tg.us_lon == pytest.approx(-tg.d_lon, abs=1e-12)
    assert tracking.c_lon @ tg.xs_lon == pytest.approx([0.3, 0.0], abs=1e-12)
    # the lateral rows hold with sin(phi), the steady turn's gravity term; phi itself is the target
    xs_lin = tg.xs_lat.copy()
    xs_lin[3] = math.sin(math.radians(5))
    assert (lat.ad - np.eye(4)) @ xs_lin + lat.bd @ tg.us_lat == pytest.approx(-tg.d_lat, abs=1e-12)
    assert tg.xs_lat[3] == pytest.approx(math.radians(5))


def test_the_estimate_moves_only_with_the_applied_input_at_the_model_period():
    tracking = Tracking(ART)
    s = to_state(Plant(load_airframe("mh850").scaled(mass=1.1), PlantConfig()).truth)
    trim, ts = ART.trim, ART.lon.ts_s
    applied = (trim.throttle, trim.elevator_rad, trim.aileron_rad)
    tracking.targets(s, trim.airspeed_mps, 100.0, 0.0, ts, applied=applied)  # nothing to compare with
    tracking.targets(s, trim.airspeed_mps, 100.0, 0.0, ts)  # the applied input unknown
    tracking.targets(s, trim.airspeed_mps, 100.0, 0.0, 3 * ts, applied=applied)  # another period
    assert tracking.est_lon.updates == tracking.est_lat.updates == 0 and np.all(tracking.d_lon == 0.0)
    tg = tracking.targets(s, trim.airspeed_mps, 100.0, 0.0, ts, applied=applied)
    assert tracking.est_lon.updates == 1 and np.any(tg.d_lon != 0.0)


def _fly_heavy(variant: str, gain: float | None):
    """Hold trim references for 2 x HALF_S on a plant 10 % heavier than the design; the figures of
    the second half (after the estimate has settled) and the output errors of its last 2 s."""
    ctrl = make_controller("trmpc", variant=variant)
    if gain is not None:
        ctrl.tracking.gain = gain
    ctrl.reset()
    plant = Plant(load_airframe("mh850").scaled(mass=1.1), PlantConfig(seed=3, disturbance="paper"))
    trim = ctrl.artifact.trim
    fly_attitude(ctrl, plant, HALF_S, trim.airspeed_mps, 100.0, 0.0)
    first = {k: (f.tube_ticks, f.contained) for k, f in ctrl.status.axes.items()}
    log = fly_attitude(ctrl, plant, HALF_S, trim.airspeed_mps, 100.0, 0.0)
    second = {
        k: (f.contained - first[k][1]) / (f.tube_ticks - first[k][0]) for k, f in ctrl.status.axes.items()
    }
    errors = (
        abs(float(np.mean(log["altitude"][-40:])) - 100.0),
        abs(float(np.mean(log["airspeed"][-40:])) - trim.airspeed_mps),
    )
    return ctrl, second, errors


@pytest.mark.parametrize("variant", ["mayne", "paper"])
def test_a_ten_percent_heavier_aircraft_flies_without_offset_and_inside_the_tube(variant, record_property):
    ctrl, second, (h_err, v_err) = _fly_heavy(variant, None)
    off, second_off, (h_err_off, v_err_off) = _fly_heavy(variant, 0.0)
    record_property("h_error_m", h_err)
    record_property("h_error_without_estimate_m", h_err_off)
    record_property("lon_containment_second_half", second["lon"])
    record_property("lon_containment_second_half_without_estimate", second_off["lon"])
    # without the estimate the heavier aircraft settles ~0.3 m low; with it the offset goes. On the
    # paper's W x - z then also leaves the tube at every tick (the constant offset is 3-12 tube
    # widths); the shipped tube, sized for the measured model error, holds it either way
    assert h_err_off > 0.1
    assert h_err < 0.01 and v_err < 0.01
    assert h_err < 0.1 * h_err_off
    if ctrl.artifact.summary["lon"].get("w_source") != "measured":
        assert second_off["lon"] < 0.5
    assert second["lon"] >= 0.99
    assert second["lat"] >= second_off["lat"]
    for c in (ctrl, off):
        assert c.status.qp_fallbacks == 0
        assert all(f.x_violations == 0 and f.u_violations == 0 for f in c.status.axes.values())
    assert np.all(np.abs(ctrl.tracking.d_lon) < ctrl.tracking.est_lon.limit)  # measured, not clipped
