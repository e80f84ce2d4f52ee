"""The vector-field guidance law: course to the line or orbit, turn feed-forward."""

from __future__ import annotations

import math

import pytest
from scipy import constants

from autopilot.guidance.paths import Line, Orbit, path_profile
from autopilot.guidance.vector_field import GuidanceGains, follow_line, follow_orbit

GAINS = GuidanceGains(math.radians(60), 0.04, 2.0, 1.0, 2.0)


def test_vector_field_points_back_to_the_line():
    line = Line((0.0, 0.0), (0.0, 1000.0))  # due east
    on = follow_line(line, (0.0, 100.0), GAINS)
    assert on.course_rad == pytest.approx(math.pi / 2) and on.xtrack_m == pytest.approx(0.0)
    south = follow_line(line, (-50.0, 100.0), GAINS)  # right of an eastbound path: turn left (north)
    assert south.xtrack_m == pytest.approx(50.0) and south.course_rad < math.pi / 2
    assert math.pi / 2 - south.course_rad <= math.radians(60) + 1e-9


def test_turn_feed_forward_from_the_waypoints_ahead():
    radius = 32.0
    arc = [(radius * math.sin(k * 0.3), radius * (1 - math.cos(k * 0.3))) for k in range(1, 10)]
    _, curvature = path_profile(((0.0, 0.0), *arc), 25.0)
    assert curvature == pytest.approx(1 / radius, rel=0.02)
    line = Line((-100.0, 0.0), (0.0, 0.0), tuple(arc))
    far = follow_line(line, (-80.0, 0.0), GAINS, 13.5)  # 80 m before the arc: nothing yet
    near = follow_line(line, (-10.0, 0.0), GAINS, 13.5)  # 10 m before, within the 2 s lead
    assert far.roll_ff_rad == 0.0
    assert near.roll_ff_rad == pytest.approx(math.atan(13.5**2 / (constants.g * radius)), rel=0.05)


def test_orbit_course_and_feed_forward():
    orbit = Orbit((0.0, 0.0), 60.0)
    g = follow_orbit(orbit, (60.0, 0.0), 13.5, GAINS)  # on the circle, due north of the centre
    assert g.course_rad == pytest.approx(math.pi / 2)  # clockwise: heading east
    assert g.roll_ff_rad == pytest.approx(math.atan(13.5**2 / (constants.g * 60.0)))
    ccw = follow_orbit(Orbit((0.0, 0.0), 60.0, ccw=True), (60.0, 0.0), 13.5, GAINS)
    assert ccw.course_rad == pytest.approx(-math.pi / 2) and ccw.roll_ff_rad < 0
