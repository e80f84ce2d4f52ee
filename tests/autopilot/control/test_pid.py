"""The PID baseline's saturation handling: conditional-integration anti-windup (no memory of a
saturated stretch), the altitude PI held while the elevator is at its limit, commands inside the
elevon travel for any state, a Dutch-roll damper that long gusts do not hold, and level flight held in
moderate turbulence on the nonlinear plant."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.control.api import VehicleState
from autopilot.control.factory import make_controller
from autopilot.control.mixing import SURFACE_LIMIT_RAD, unmix
from autopilot.control.pid import SaturatingPI
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig
from tests.autopilot.control.closedloop import fly_attitude, trim_state


def _level(ctrl, **changes) -> VehicleState:
    """The trim state of ``ctrl``'s design at 100 m, with ``changes``."""
    return trim_state(ctrl.artifact.trim, **changes)


def test_a_saturated_pi_does_not_integrate_and_leaves_saturation_at_once():
    pi = SaturatingPI(kp=1.0, ki=1.0, lo=-1.0, hi=1.0)
    for _ in range(2000):  # 100 s pushed hard into the upper limit
        assert pi.step(5.0, 0.05, 0.0) == 1.0
    assert pi.integral == 0.0
    # the error reverses: the output follows it on the very next tick (a wound-up integrator of
    # 2000 * 0.05 * 5 = 500 would hold it at the limit for minutes)
    assert pi.step(-0.5, 0.05, 0.0) < 0.0


def test_a_saturated_pi_integrates_again_when_the_error_pulls_it_back():
    pi = SaturatingPI(kp=0.0, ki=1.0, lo=-1.0, hi=1.0, integral=3.0)
    pi.step(-1.0, 0.1, 0.0)
    assert math.isclose(pi.integral, 2.9)


def test_a_blocked_actuator_stops_the_integral_only_in_the_direction_it_cannot_go():
    pi = SaturatingPI(kp=0.1, ki=1.0, lo=-10.0, hi=10.0)
    pi.step(1.0, 0.1, 0.0, blocked=+1)
    assert pi.integral == 0.0
    pi.step(-1.0, 0.1, 0.0, blocked=+1)
    assert math.isclose(pi.integral, -0.1)
    pi.step(-1.0, 0.1, 0.0, blocked=-1)
    assert math.isclose(pi.integral, -0.1)


def test_the_altitude_integral_holds_while_the_elevator_is_at_its_limit():
    """A long stretch with the elevator saturated leaves no trace: afterwards the controller
    commands what a fresh one does."""
    worn, fresh = make_controller("pid"), make_controller("pid")
    trim = worn.artifact.trim
    # 1 m below the reference (a pitch reference inside its limits) but pitched far down: the
    # pitch loop asks for more nose-up elevator than there is
    nose_down = _level(worn, altitude_m=99.0, pitch_rad=trim.theta_rad - 0.6)
    for k in range(1200):
        cmd = worn.step_attitude(replace(nose_down, time_s=0.05 * k), trim.airspeed_mps, 100.0, 0.0)
        elevator, _ = unmix(cmd.elevon_right_rad, cmd.elevon_left_rad)
        assert math.isclose(elevator, worn.artifact.limits.elevator_min_rad)
    level = _level(worn, altitude_m=99.0, time_s=60.0)
    fresh.step_attitude(replace(level, time_s=59.95), trim.airspeed_mps, 100.0, 0.0)
    assert worn.step_attitude(level, trim.airspeed_mps, 100.0, 0.0) == fresh.step_attitude(
        level, trim.airspeed_mps, 100.0, 0.0
    )


def test_commands_stay_inside_the_elevon_travel_for_any_state():
    ctrl = make_controller("pid")
    rng = np.random.default_rng(7)
    for k in range(3000):
        s = _level(
            ctrl,
            time_s=0.05 * k,
            altitude_m=float(rng.uniform(-100.0, 400.0)),
            roll_rad=float(rng.uniform(-math.pi, math.pi)),
            pitch_rad=float(rng.uniform(-1.5, 1.5)),
            p_radps=float(rng.uniform(-5.0, 5.0)),
            q_radps=float(rng.uniform(-5.0, 5.0)),
            airspeed_mps=float(rng.uniform(0.0, 40.0)),
        )
        cmd = ctrl.step_attitude(s, float(rng.uniform(5, 25)), 100.0, float(rng.uniform(-1.0, 1.0)))
        elevator, aileron = unmix(cmd.elevon_right_rad, cmd.elevon_left_rad)
        assert abs(elevator) + abs(aileron) <= SURFACE_LIMIT_RAD + 1e-12
        assert 0.0 <= cmd.throttle <= 1.0
    assert ctrl.surface_clips == 0


def _aileron(ctrl, state) -> float:
    cmd = ctrl.step_attitude(state, 13.5, 100.0, 0.0)
    return unmix(cmd.elevon_right_rad, cmd.elevon_left_rad)[1]


def test_a_held_sideslip_moves_the_ailerons_then_washes_out():
    """The Dutch-roll damper answers a sideslip change at once (kv_slip per m/s) and fades it with
    its washout, so a long gust does not hold the aileron against it."""
    calm, slipped = make_controller("pid"), make_controller("pid")
    kv, tau = calm.gains.kv_slip, calm.gains.slip_washout_s
    assert kv != 0.0
    dt = 0.02
    for ctrl in (calm, slipped):
        _aileron(ctrl, _level(ctrl))
    steps = int(round(8 * tau / dt))
    gaps = []
    for k in range(1, steps + 1):
        t = k * dt
        gaps.append(
            _aileron(slipped, _level(slipped, time_s=t, v_mps=1.0, beta_rad=math.asin(1.0 / 13.5)))
            - _aileron(calm, _level(calm, time_s=t))
        )
    assert gaps[0] == pytest.approx(kv * (1.0 - dt / tau), rel=1e-6)
    assert abs(gaps[-1]) < 1e-3 * abs(kv)


@pytest.mark.parametrize("airframe", ["mh850", "aerosonde"])
def test_the_sideslip_damper_damps_the_dutch_roll_the_roll_pd_leaves(airframe):
    from autopilot.control.artifact import load
    from autopilot.control.design.build import REFERENCE_ALTITUDE_M, design_airspeed
    from autopilot.control.design.pid_gains import LoopBandwidths, least_damping, roll_loop
    from sim.linearize import linearize

    gains = load(airframe=airframe).pid
    lat = linearize(
        load_airframe(airframe), airspeed=design_airspeed(airframe), altitude=REFERENCE_ALTITUDE_M, ts=None
    ).lat

    def zeta(kv):
        return least_damping(roll_loop(lat.A, lat.B, gains.kp_roll, gains.kd_roll, kv, gains.slip_washout_s))

    target = LoopBandwidths().slip_zeta
    assert zeta(0.0) < target
    assert zeta(gains.kv_slip) == pytest.approx(target, abs=1e-6)


def test_level_flight_in_moderate_turbulence_holds_roll_and_height():
    ctrl = make_controller("pid")
    plant = Plant(
        load_airframe("mh850"),
        PlantConfig(seed=1, turbulence="moderate", disturbance="paper", spread=0.1),
    )
    log = fly_attitude(ctrl, plant, 60.0, 13.5, 100.0, 0.0)
    assert np.degrees(np.abs(log["roll"]).max()) < 10.0
    assert 100.0 - log["altitude"].min() < 15.0
    assert ctrl.surface_clips == 0
