"""The truth estimator: attitude, wind and air data from one truth sample."""

from __future__ import annotations

import math

import pytest

from autopilot.geo import LocalFrame


def test_estimator_recovers_alpha_and_a_steady_wind():
    from autopilot.estimator import TruthEstimator, TruthSample

    frame = LocalFrame(45.0, 8.0, 100.0)
    alpha, yaw, tas = math.radians(5.0), math.radians(30.0), 13.5
    wind = (1.0, -2.0)  # m/s north, east
    # level flight, pitch = alpha (no climb), no sideslip: air velocity along the body x-z plane
    q = (
        math.cos(yaw / 2) * math.cos(alpha / 2),
        -math.sin(yaw / 2) * math.sin(alpha / 2),
        math.cos(yaw / 2) * math.sin(alpha / 2),
        math.sin(yaw / 2) * math.cos(alpha / 2),
    )
    vel = (tas * math.cos(yaw) + wind[0], tas * math.sin(yaw) + wind[1], 0.0)
    est = TruthEstimator(seed=3)
    for k in range(200):
        sample = TruthSample(0.05 * k, q, 0.0, 0.0, 0.0, 45.0, 8.0, 200.0, vel, tas)
        out = est.update(sample, frame)
    s = out.state
    assert s.pitch_rad == pytest.approx(alpha, abs=1e-9) and s.yaw_rad == pytest.approx(yaw, abs=1e-9)
    assert out.wind_ned[:2] == pytest.approx(wind, abs=1e-6)
    assert s.alpha_rad == pytest.approx(alpha, abs=1e-6) and s.beta_rad == pytest.approx(0.0, abs=1e-6)
    assert s.airspeed_mps == pytest.approx(tas) and s.altitude_m == pytest.approx(100.0, abs=1e-6)
    noisy = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    again = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    assert noisy.state.north_m != s.north_m and noisy.state.north_m == again.state.north_m  # seeded


def _sideslip_errors(side_force) -> tuple[float, float]:
    """Fly the PID's attitude hold on the plant for 40 s in a 6 m/s wind and moderate turbulence,
    each tick read as the autopilot reads it (HIL bytes, TickAssembler, the estimator); returns the RMS
    of the plant's true sideslip velocity and of the estimate's error (m/s)."""
    from autopilot.control.factory import make_controller
    from autopilot.estimator import TruthEstimator
    from autopilot.mavlink.plant import TickAssembler
    from sim.airframe import load_airframe
    from sim.hil import Lockstep
    from sim.plant import Plant, PlantConfig
    from tests.autopilot.control.closedloop import to_state

    plant = Plant(
        load_airframe("mh850"),
        PlantConfig(seed=2, wind_ned=(0.0, 6.0, 0.0), turbulence="moderate", disturbance="none", spread=0.0),
    )
    lockstep, ticks = Lockstep(plant), TickAssembler()
    est = TruthEstimator(seed=1, side_force=side_force)
    frame = LocalFrame(*plant.config.home)
    ctrl = make_controller("pid")
    true_v, errors = [], []
    for k in range(800):
        (tick,) = ticks.feed(lockstep.make_tick())
        v = est.update(tick.truth, frame).state.v_mps
        if k >= 100:  # the wind estimate has settled
            true_v.append(plant.truth.v_mps)
            errors.append(v - plant.truth.v_mps)
        cmd = ctrl.step_attitude(to_state(plant.truth), 13.5, 100.0, 0.0)
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=0.05)
    rms = lambda x: math.sqrt(sum(e * e for e in x) / len(x))  # noqa: E731
    return rms(true_v), rms(errors)


def test_the_sideslip_from_the_lateral_accelerometer_follows_the_plants_through_gusts():
    from autopilot.control.artifact import load

    sideslip, error = _sideslip_errors(load(airframe="mh850").side_force)
    _, lagged = _sideslip_errors(None)  # v from the wind estimate, which lags every gust
    assert sideslip > 0.2  # the gusts do move it
    assert error < 0.1 * sideslip
    assert lagged > 5.0 * error


def test_the_sideslip_needs_airspeed_and_an_airframe_with_side_force():
    from autopilot.control.artifact import SideForce
    from autopilot.estimator import sideslip_velocity

    side = SideForce(per_v_m2pkg=-0.05, per_p_m3pkg=0.0, per_r_m3pkg=0.0078)
    assert sideslip_velocity(side, 0.5, 13.0, 13.5, 0.0, 0.0) < 0.0  # a force to the right: v to the left
    assert sideslip_velocity(side, 0.5, 0.0, 13.5, 0.0, 0.0) is None  # no indicated airspeed
    assert sideslip_velocity(side, 0.5, 2.0, 2.0, 0.0, 0.0) is None  # on the ground
    assert sideslip_velocity(SideForce(0.0, 0.0, 0.0), 0.5, 13.0, 13.5, 0.0, 0.0) is None
    assert abs(sideslip_velocity(side, 50.0, 13.0, 13.5, 0.0, 0.0)) == pytest.approx(13.5 * 0.5)  # 30 deg
