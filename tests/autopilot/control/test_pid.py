"""The PID baseline's saturation handling: conditional-integration anti-windup (no memory of a
saturated stretch), the altitude PI held while the elevator is at its limit, commands inside the
elevon travel for any state, a roll loop that side gusts do not drive, and level flight held in
moderate turbulence on the nonlinear plant."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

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


def test_a_side_gust_does_not_move_the_ailerons():
    """The air-relative sideslip velocity is what turbulence moves; the roll loop does not feed it
    back (with it, light turbulence drove the aileron into its limit and the roll loop diverged)."""
    calm, gusty = make_controller("pid"), make_controller("pid")
    s = _level(calm, roll_rad=0.1, p_radps=0.2)
    gust = replace(s, v_mps=2.0, beta_rad=math.asin(2.0 / 13.5))
    assert calm.step_attitude(s, 13.5, 100.0, 0.0) == gusty.step_attitude(gust, 13.5, 100.0, 0.0)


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
