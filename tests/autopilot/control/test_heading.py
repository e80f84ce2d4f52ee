"""Course PI (autopilot.control.heading): proportional action, integral action and its anti-windup."""

import math

import pytest

from autopilot.control.heading import CoursePI


def test_integrates_a_small_course_error_on_a_straight():
    pi = CoursePI(kp=2.0, ki=1.0, roll_limit_rad=math.radians(35))
    first = pi.step(0.05, 0.0, 0.05)
    assert first == pytest.approx(2.0 * 0.05 + 1.0 * 0.05 * 0.05)
    for _ in range(19):
        out = pi.step(0.05, 0.0, 0.05)
    assert pi.integral == pytest.approx(20 * 0.05 * 0.05) and out > first


def test_holds_the_integral_through_a_turn_and_a_large_course_change():
    pi = CoursePI(kp=2.0, ki=1.0, roll_limit_rad=math.radians(35))
    turn_ff = math.atan(13.5**2 / (9.80665 * 32.2))  # the survey's 30 deg turns
    for _ in range(40):
        pi.step(0.05, 0.0, 0.05, feedforward_rad=turn_ff)
    assert pi.integral == 0.0
    for _ in range(40):
        pi.step(0.5, 0.0, 0.05)  # outside the error zone
    assert pi.integral == 0.0


def test_output_is_clipped_and_does_not_wind_up_in_saturation():
    pi = CoursePI(kp=2.0, ki=1.0, roll_limit_rad=math.radians(35))
    pi.integral = 0.4
    out = pi.step(0.15, 0.0, 0.05, feedforward_rad=0.0)
    assert out == pytest.approx(math.radians(35))
    assert pi.integral == 0.4  # pushing further into saturation: frozen
    pi.step(-0.15, 0.0, 0.05)
    assert pi.integral == pytest.approx(0.4 - 0.15 * 0.05)  # driving back out: integrates


def test_the_guidance_law_bank_limit_clips_below_the_roll_limit():
    pi = CoursePI(kp=2.0, ki=1.0, roll_limit_rad=math.radians(35))
    limit = math.radians(31)
    assert pi.step(0.5, 0.0, 0.05, math.radians(20), limit) == pytest.approx(limit)
    assert pi.step(-0.5, 0.0, 0.05, -math.radians(20), limit) == pytest.approx(-limit)
    # a looser law limit leaves the controller's own
    assert pi.step(0.5, 0.0, 0.05, 0.0, math.radians(60)) == pytest.approx(math.radians(35))


def test_gains_follow_the_ground_speed_below_the_design_airspeed():
    from autopilot.control.heading import GROUND_SPEED_SCALE_MIN, ground_speed_scale

    # B&M: kp, ki proportional to V_g; the design's V_g is its still-air airspeed
    assert ground_speed_scale(5.4, 13.5) == pytest.approx(0.4)
    assert ground_speed_scale(21.5, 13.5) == 1.0  # a tail wind keeps the designed gains
    assert ground_speed_scale(0.0, 13.5) == GROUND_SPEED_SCALE_MIN
    full, scaled = (CoursePI(kp=2.0, ki=1.0, roll_limit_rad=math.radians(35)) for _ in range(2))
    for _ in range(10):
        a = full.step(0.05, 0.0, 0.05)
        b = scaled.step(0.05, 0.0, 0.05, gain_scale=0.4)
    assert b == pytest.approx(0.4 * a)
