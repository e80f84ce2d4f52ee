"""Reference shaping (autopilot/control/shaping.py) and where the TRMPC uses it."""

import math

import pytest

from autopilot.control.factory import make_controller
from autopilot.control.shaping import RampRates, ReferenceRamp
from autopilot.control.tracking import effective_gain

RATES = RampRates(airspeed_mps2=0.5, altitude_mps=1.5, roll_radps=math.radians(60.0))


def test_a_step_starts_at_the_measured_values_and_moves_at_its_rates():
    ramp = ReferenceRamp(RATES)
    measured, commanded = (13.0, 100.0, 0.0), (14.0, 108.0, math.radians(20.0))
    first = ramp.step(measured, commanded, 0.1)
    assert first == pytest.approx((13.05, 100.15, math.radians(6.0)))
    refs = first
    for _ in range(200):  # the measured values are only used on the first tick
        refs = ramp.step((0.0, 0.0, 0.0), commanded, 0.1)
    assert refs == pytest.approx(commanded)
    ramp.reset()
    assert ramp.step(measured, commanded, 0.1) == pytest.approx(first)


def test_a_slow_reference_passes_unchanged():
    ramp = ReferenceRamp(RATES)
    refs = ramp.step((13.5, 100.0, 0.0), (13.5, 100.0, 0.0), 0.1)
    for k in range(1, 20):
        commanded = (13.5 + 0.01 * k, 100.0 + 0.1 * k, 0.05 * k)
        refs = ramp.step((0.0, 0.0, 0.0), commanded, 0.1)
        assert refs == pytest.approx(commanded)


def test_only_a_design_on_the_measured_w_shapes_its_references():
    shipped = make_controller("trmpc")
    paper = make_controller("trmpc", weights="paper")
    assert shipped.artifact.summary["lon"]["w_source"] == "measured" and shipped.ramp is not None
    assert paper.artifact.summary["lon"]["w_source"] == "paper" and paper.ramp is None


def test_the_disturbance_estimate_starts_as_a_running_mean():
    assert [effective_gain(0.2, k) for k in range(6)] == pytest.approx([1.0, 0.5, 1 / 3, 0.25, 0.2, 0.2])
    assert effective_gain(0.0, 0) == 0.0  # an estimator switched off stays off
