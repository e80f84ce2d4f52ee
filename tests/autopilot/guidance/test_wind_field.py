"""The ground-speed-scaled vector field: the same convergence in time at every ground speed, and a
roll feed-forward that never asks more than GUID_FF_ROLL_MAX."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance import LAWS, Line, Orbit
from autopilot.guidance.vector_field import VectorField
from autopilot.guidance.wind_field import GroundSpeedField, gain_scale
from autopilot.params import Params

LANE = Line((0.0, 0.0), (400.0, 0.0))


def test_registered_and_selectable_by_parameter():
    assert LAWS["wind_field"] is GroundSpeedField
    assert LAWS.code("wind_field") == 1


def test_gain_scale_is_reference_over_ground_speed_within_its_limits():
    assert gain_scale(13.5, 13.5) == 1.0
    assert gain_scale(18.5, 13.5) == pytest.approx(13.5 / 18.5)
    assert gain_scale(0.5, 13.5) == 2.5  # a near-hover headwind does not blow the gain up
    assert gain_scale(60.0, 13.5) == 0.4


def test_at_the_reference_ground_speed_it_is_the_vector_field():
    params = Params()
    for p in ((100.0, 7.0), (50.0, -25.0)):
        a = GroundSpeedField(params).follow(LANE, p, 13.5, 0.1)
        b = VectorField(params).follow(LANE, p, 13.5, 0.1)
        assert a.course_rad == pytest.approx(b.course_rad) and a.roll_ff_rad == pytest.approx(b.roll_ff_rad)


@pytest.mark.parametrize("ground_speed", [8.5, 13.5, 18.5, 21.5])
def test_cross_track_convergence_rate_in_time_does_not_depend_on_ground_speed(ground_speed):
    # near the path the field's course offset is chi_inf (2/pi) k e; the cross-track rate is
    # V_g sin(offset) ~ V_g chi_inf (2/pi) k e: with k scaled by V_ref / V_g it is V_ref's
    params = Params()
    law = GroundSpeedField(params)
    e = 2.0
    out = law.follow(LANE, (100.0, e), ground_speed, 0.0)
    rate = ground_speed * math.sin(-out.course_rad)
    reference = law.follow(LANE, (100.0, e), 13.5, 0.0)
    assert rate == pytest.approx(13.5 * math.sin(-reference.course_rad), rel=0.02)


def test_the_turn_feed_forward_is_clipped_to_the_bank_it_may_ask():
    params = Params()
    params.set("GUID_FF_ROLL_MAX", 25.0)
    tight = Orbit((0.0, 0.0), 30.0)
    out = GroundSpeedField(params).follow(tight, (30.0, 0.0), 21.5, math.pi / 2)
    assert abs(out.roll_ff_rad) == pytest.approx(math.radians(25.0))
    free = VectorField(params).follow(tight, (30.0, 0.0), 21.5, math.pi / 2)
    assert abs(free.roll_ff_rad) > math.radians(40.0)
