"""The ground-speed floor (autopilot.guidance.ground_speed) and the slow-flight bank head-room (npfg)."""

import math

import pytest

from autopilot.guidance.ground_speed import airspeed_for_ground_speed
from autopilot.guidance.npfg import LOW_SPEED_BANK_MIN_RAD, ground_along, low_speed_bank_limit


def test_a_head_wind_raises_the_airspeed_to_the_ground_speed_floor():
    # 10 m/s straight against an eastbound course: 13.5 m/s leaves 3.5 m/s, the floor asks 15
    wind = (0.0, -10.0)
    raised = airspeed_for_ground_speed(13.5, math.pi / 2, wind, 5.0, 20.0)
    assert raised == pytest.approx(15.0)
    assert ground_along(raised, wind, math.pi / 2)[0] == pytest.approx(5.0)
    # a crosswind as well: the ground speed the raised airspeed gives is the floor, exactly
    wind = (-6.0, -8.0)
    raised = airspeed_for_ground_speed(13.5, math.pi / 2, wind, 5.0, 20.0)
    assert ground_along(raised, wind, math.pi / 2)[0] == pytest.approx(5.0)


def test_the_floor_never_lowers_the_airspeed_nor_passes_the_maximum():
    assert airspeed_for_ground_speed(13.5, 0.0, (0.0, 0.0), 5.0, 20.0) == 13.5  # still air
    assert airspeed_for_ground_speed(13.5, 0.0, (8.0, 0.0), 5.0, 20.0) == 13.5  # a tail wind
    assert airspeed_for_ground_speed(13.5, 0.0, (-18.0, 0.0), 5.0, 20.0) == 20.0  # capped
    assert airspeed_for_ground_speed(13.5, 0.0, (-12.0, 0.0), 0.0, 20.0) == 13.5  # 0: off


def test_slow_flight_scales_the_course_loops_bank_head_room_to_the_still_air_turn_rate():
    limit = math.radians(31.0)
    assert low_speed_bank_limit(limit, 13.5, 13.5) == limit  # still air: as designed
    assert low_speed_bank_limit(limit, 20.0, 13.5) == limit  # a tail wind: as designed
    half = low_speed_bank_limit(limit, 6.75, 13.5)
    # the course rate g tan(phi) / V_g that half the ground speed gives is the still-air one
    assert math.tan(half) / 6.75 == pytest.approx(math.tan(limit) / 13.5)
    assert low_speed_bank_limit(limit, 0.0, 13.5) == LOW_SPEED_BANK_MIN_RAD
