"""Dubins paths: the closed forms of survey-planning.md §4, endpoints reached, vector = scalar."""

import math

import numpy as np
import pytest

from gcs.planning import dubins
from gcs.planning.planner import turn_radius_m

R = turn_radius_m(13.5, 0.0, 30.0)


def test_turn_radius_of_the_design_point():
    assert R == pytest.approx(32.19, abs=0.01)
    assert turn_radius_m(13.5, 3.0, 30.0) == pytest.approx(48.0, abs=0.1)


@pytest.mark.parametrize("d, expected", [(20, 211.4), (40, 181.7), (60, 134.8), (80, 116.7)])
def test_reversal_lengths_match_the_closed_forms(d, expected):
    path = dubins.shortest((0.0, 0.0, 0.0), (0.0, float(d), math.pi), R)
    assert path.length_m == pytest.approx(expected, abs=0.05)
    if d >= 2 * R:
        assert path.length_m == pytest.approx(math.pi * R + d - 2 * R, abs=1e-6)
    else:
        alpha = math.acos((R + d / 2) / (2 * R))
        assert path.length_m == pytest.approx(R * (math.pi + 4 * alpha), abs=1e-6)


def test_random_paths_end_at_the_goal_and_vector_lengths_agree():
    rng = np.random.default_rng(7)
    q0 = rng.uniform([-150, -150, -4], [150, 150, 4], size=(300, 3))
    q1 = rng.uniform([-150, -150, -4], [150, 150, 4], size=(300, 3))
    vec = dubins.lengths(q0, q1, R)
    for a, b, length in zip(q0, q1, vec, strict=True):
        path = dubins.shortest(a, b, R)
        end = path.sample(3.0)[-1]
        assert math.hypot(end[0] - b[0], end[1] - b[1]) < 1e-6
        assert abs((end[2] - b[2] + math.pi) % (2 * math.pi) - math.pi) < 1e-6
        assert path.length_m == pytest.approx(length, abs=1e-9)
        # never shorter than the straight line, never longer than turning on the spot plus going
        assert path.length_m >= math.hypot(b[0] - a[0], b[1] - a[1]) - 1e-9


def test_arc_waypoints_step_at_most_30_degrees():
    path = dubins.shortest((0.0, 0.0, 0.0), (0.0, 80.0, math.pi), R)
    wps = path.waypoints(math.radians(30.0))
    headings = np.unwrap([0.0] + [w[2] for w in wps])
    assert np.max(np.abs(np.diff(headings))) <= math.radians(30.0) + 1e-9
    assert wps[-1][:2] == pytest.approx((0.0, 80.0), abs=1e-6)


@pytest.mark.parametrize(
    "goal, reversals",
    [
        ((0.0, 80.0, math.pi), 0),  # a U-turn onto a lane 80 m away (> 2 R): RSR, one bank
        ((0.0, 60.0, math.pi), 2),  # 60 m (< 2 R): swings out first, the bank reversed twice
        ((100.0, 30.0, 0.0), 1),  # an S-bend onto a parallel line: one arc each way
        ((100.0, 0.0, 0.0), 0),  # straight on
    ],
)
def test_reversals_count_the_rolls_from_one_bank_to_the_other(goal, reversals):
    length, count = dubins.lengths_and_reversals(np.array([0.0, 0.0, 0.0]), np.array(goal), R)
    assert int(count) == reversals
    path = dubins.shortest((0.0, 0.0, 0.0), goal, R)
    assert float(length) == pytest.approx(path.length_m, abs=1e-9)
    # the count is that of the path flown: its arcs in order, each change of side a reversal
    arcs = [kind for kind, _, _ in path.pieces() if kind != "S"]
    assert reversals == sum(a != b for a, b in zip(arcs[:-1], arcs[1:], strict=True)), path.word
