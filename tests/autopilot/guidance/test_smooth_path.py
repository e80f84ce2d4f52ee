"""The smooth path through a waypoint polyline: fillet arcs tangent to both legs, continuous course,
the closest point and its signed error."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance.paths import Line, wrap_pi
from autopilot.guidance.smooth_path import closest, course_at, piece_at, pieces, vertex_s
from autopilot.navigator.commands.waypoint import passed
from tests.autopilot.guidance.kinematic import arc_points

R = 32.2
# a lane east, a left U-turn sampled every 30 deg as the planner does, the next lane west
U_TURN = tuple([(0.0, 0.0), *arc_points((R, 300.0), R, math.pi, -math.pi), (2 * R, 0.0)])


def test_pieces_join_with_continuous_position_and_course():
    ps = pieces(U_TURN)
    for a, b in zip(ps[:-1], ps[1:], strict=True):
        end, course_end = piece_at(a, a.length)
        start, course_start = piece_at(b, 0.0)
        assert math.dist(end, start) < 1e-9
        assert abs(wrap_pi(course_end - course_start)) < 1e-9
        assert b.s0 == pytest.approx(a.s0 + a.length)


def test_a_turn_sampled_at_equal_chords_is_one_radius_through_the_chord_midpoints():
    chord = 2 * R * math.sin(math.radians(15.0))
    inner = [p for p in pieces(U_TURN) if p.curvature != 0.0][1:-1]  # the ends meet the lanes
    assert inner
    for p in inner:
        assert abs(1.0 / p.curvature) == pytest.approx((chord / 2) / math.tan(math.radians(15.0)))
        assert p.curvature < 0  # a left turn


def test_course_is_continuous_along_the_path():
    total = pieces(U_TURN)[-1].s0 + pieces(U_TURN)[-1].length
    steps = [course_at(U_TURN, 0.25 * i) for i in range(int(total / 0.25))]
    jumps = [abs(wrap_pi(b - a)) for a, b in zip(steps[:-1], steps[1:], strict=True)]
    assert max(jumps) < 0.25 * (1.0 / 28.0) + 1e-6  # no more than the tightest arc turns in 0.25 m


def test_closest_point_error_is_positive_right_of_the_path():
    lane = ((0.0, 0.0), (0.0, 300.0))  # east
    right = closest(lane, (-5.0, 100.0), (0.0, 300.0))  # south of an eastbound lane: its right
    assert right.error == pytest.approx(5.0) and right.s == pytest.approx(100.0)
    assert closest(lane, (3.0, 50.0), (0.0, 300.0)).error == pytest.approx(-3.0)
    # outside a left turn is its right
    out = closest(U_TURN, (R, 300.0 + R + 4.0), (0.0, math.inf))
    assert out.error > 3.0 and out.curvature < 0


def test_a_path_needs_two_distinct_points():
    with pytest.raises(ValueError):
        pieces(((1.0, 2.0), (1.0, 2.0)))


def test_a_corner_flown_again_on_a_later_lap_is_found_on_this_lap():
    square = [(300.0, 0.0), (300.0, 300.0), (0.0, 300.0), (0.0, 0.0)]
    points = tuple([(0.0, 0.0), *square, *square])
    first_lap_corner = vertex_s(points, 1)
    assert first_lap_corner < pieces(points)[3].s0  # the first fillet, not the same corner a lap on
    assert abs(closest(points, (300.0, 0.0), (-math.inf, math.inf)).s - first_lap_corner) < 1e-6


def test_a_waypoint_where_the_path_turns_is_passed_at_the_corner_bisector():
    corner = Line((0.0, 0.0), (100.0, 0.0), ((100.0, 100.0),))
    # the fillet tangent to both legs crosses the bisector, never the perpendicular through the corner
    assert passed(corner, (95.0, 10.0)) and not passed(corner, (95.0, 2.0))
    straight_on = Line((0.0, 0.0), (100.0, 0.0), ((200.0, 0.0),))
    assert passed(straight_on, (100.5, 30.0)) and not passed(straight_on, (99.5, 30.0))


def test_a_point_the_path_runs_straight_through_does_not_shorten_the_next_fillet():
    # a lane east to its end (200 m), the run-out (10 m), a left U-turn sampled every 30 deg: the
    # lane's end is a waypoint (the camera switches there), rounded as a mission's 1e-7 deg are
    # (about 1 cm); the arc's first corner is rounded over half a chord as if it were not there
    # (counted as a corner, it halved that fillet and left a straight gap in the turn)
    arc = arc_points((R, 210.0), R, math.pi, -math.pi)
    chord = math.dist(arc[0], arc[1])
    with_end = ((0.0, 0.0), (0.004, 200.0), *arc)
    without = ((0.0, 0.0), *arc)
    assert len(pieces(with_end)) == len(pieces(without))
    for a, b in zip(pieces(with_end), pieces(without), strict=True):
        assert a.s0 == pytest.approx(b.s0, abs=1e-6)
        assert a.length == pytest.approx(b.length, abs=1e-6)
        assert a.curvature == pytest.approx(b.curvature, rel=1e-6)
    first_arc = next(p for p in pieces(with_end) if p.curvature != 0.0)
    assert first_arc.start[1] == pytest.approx(210.0 - chord / 2.0, abs=1e-3)
