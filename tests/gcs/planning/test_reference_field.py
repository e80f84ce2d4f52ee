"""The paper's field (200 m x 150 m, 20 m lanes, R = 32.2 m): coverage, feasibility, length, items."""

import math

import numpy as np
import pytest
from shapely.geometry import LineString

from gcs.planning import default_scenario, dubins, plan_survey
from gcs.planning import order as order_mod
from gcs.planning.lanes import Lane, coverage_fraction
from gcs.planning.planner import lane_states, turn_radius_m
from mavwire.dialect import mav

R = turn_radius_m(13.5, 0.0, 30.0)


@pytest.fixture(scope="module")
def plan():
    return plan_survey(default_scenario())


def _turn_costs(lanes, band):
    entries, exits = lane_states(lanes, band)
    n = len(entries)
    cost = dubins.lengths(exits[:, None, :], entries[None, :, :], R)
    idx = np.arange(n)
    cost[idx, idx] = np.inf
    cost[idx, idx ^ 1] = np.inf
    return cost, np.zeros(n)


def _length(nodes, cost, zero, lanes, band):
    return order_mod.path_cost(nodes, cost, zero, zero) + sum(lane.length_m + 2 * band for lane in lanes)


def test_lanes_are_east_west_centred_and_cover_the_whole_field(plan):
    assert plan.summary["lane_bearing_deg"] == pytest.approx(90.0)
    assert plan.lane_spacing_m == pytest.approx(20.0, abs=1e-6)
    offsets = sorted(lane.start[1] for lane in plan.lanes)
    assert offsets == pytest.approx([-70, -50, -30, -10, 10, 30, 50, 70], abs=0.01)
    assert all(lane.length_m == pytest.approx(200.0, abs=0.01) for lane in plan.lanes)
    assert coverage_fraction(plan.field.polygon, plan.lanes, plan.footprint_m[0]) == pytest.approx(
        1.0, abs=1e-9
    )
    assert plan.summary["coverage_pct"] == 100.0


def test_path_is_dubins_feasible(plan):
    """No three consecutive path points bend tighter than the turn radius."""
    p = plan.path
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 1e-6])
    p = p[keep]
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = (np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    bent = cross > 1e-6 * ab * bc
    radius = ab[bent] * bc[bent] * ca[bent] / (2 * cross[bent])
    assert radius.min() >= R * (1 - 1e-6)


def test_lane_order_beats_fields2cover_on_its_own_lanes():
    """Fields2Cover's 7 lanes (y = 10..130): snake 2520 m, boustrophedon 2668 m; ours <= 2200 m."""
    lanes = [Lane(k, (0.0, 10.0 + 20 * k), (200.0, 10.0 + 20 * k)) for k in range(7)]
    cost, zero = _turn_costs(lanes, 0.0)
    best = order_mod.order(cost, zero, zero)
    c = cost.tolist()
    snake = order_mod._directions([0, 2, 4, 6, 5, 3, 1], c, list(zero), list(zero))
    bous = order_mod._directions(list(range(7)), c, list(zero), list(zero))
    assert _length(snake, cost, zero, lanes, 0) == pytest.approx(2519.7, abs=0.1)
    assert _length(bous, cost, zero, lanes, 0) == pytest.approx(2668.2, abs=0.1)
    assert _length(best, cost, zero, lanes, 0) <= 2200.0
    assert _length(best, cost, zero, lanes, 0) == pytest.approx(2154.6, abs=0.1)


def test_full_coverage_survey_is_near_its_lower_bound_and_beats_snake_and_boustrophedon(plan):
    """8 lanes are needed for 100 % coverage; every 180 deg reversal is at least pi R long.

    So the survey path (lanes + 10 m bands + 7 reversals) cannot be shorter than 8*220 + 7*pi*R
    = 2468 m: the issue's 2200 m figure holds only for Fields2Cover's 7 lanes (test above).
    """
    band = plan.scenario.band_m
    survey = plan.summary["path_length_m"]["survey"]
    bound = 8 * (200 + 2 * band) + 7 * math.pi * R
    assert bound <= survey <= bound * 1.07
    lanes = sorted(plan.lanes, key=lambda lane: lane.start[1])
    lanes = [Lane(k, min(lane.start, lane.end), max(lane.start, lane.end)) for k, lane in enumerate(lanes)]
    cost, zero = _turn_costs(lanes, band)
    c = cost.tolist()
    bous = _length(order_mod._directions(list(range(8)), c, list(zero), list(zero)), cost, zero, lanes, band)
    snake = _length(
        order_mod._directions([0, 2, 4, 6, 7, 5, 3, 1], c, list(zero), list(zero)), cost, zero, lanes, band
    )
    assert survey < 0.9 * snake < 0.9 * bous


def test_home_is_the_south_west_corner_and_the_start_heads_north(plan):
    lat, lon, alt = plan.home
    e, n = plan.field.to_enu(lat, lon)
    assert (float(e), float(n)) == pytest.approx((-100.0, -75.0), abs=0.01)
    assert alt == 130.0
    assert plan.path[0] == pytest.approx([-100.0, -75.0], abs=0.01)


def test_mission_items(plan):
    its = plan.items
    assert [m.seq for m in its] == list(range(len(its)))
    assert [m.current for m in its] == [1] + [0] * (len(its) - 1)
    assert its[0].command == mav.MAV_CMD_DO_CHANGE_SPEED and its[0].param2 == 13.5
    assert its[-1].command == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert not any(m.command == mav.MAV_CMD_NAV_TAKEOFF for m in its)
    wps = [m for m in its if m.command == mav.MAV_CMD_NAV_WAYPOINT]
    assert all(m.frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT and m.z == 100.0 for m in wps)
    assert all(m.param1 == 0.0 and 0 < m.param2 <= 10.0 and math.isnan(m.param4) for m in wps)
    trig = [m for m in its if m.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert [m.param1 for m in trig] == pytest.approx([20.0, 0.0] * 8)
    # both shoot once at once: the lane's first image at its start, its last at its end
    assert all(m.param3 == 1.0 for m in trig)
    # each trigger-on follows the lane-start waypoint, which is a full band after the lead-in waypoint
    for on in (m.seq for m in trig if m.param1 > 0):
        start, lead = its[on - 1], its[on - 2]
        e, n = plan.field.to_enu([start.lat_deg, lead.lat_deg], [start.lon_deg, lead.lon_deg])
        assert math.hypot(e[0] - e[1], n[0] - n[1]) == pytest.approx(10.0, abs=0.05)


def test_waypoints_follow_the_planned_path(plan):
    wps = [m for m in plan.items if m.command == mav.MAV_CMD_NAV_WAYPOINT]
    e, n = plan.field.to_enu([m.lat_deg for m in wps], [m.lon_deg for m in wps])
    line = LineString(plan.path)
    assert max(line.distance(LineString([(a, b), (a, b + 1e-9)])) for a, b in zip(e, n, strict=True)) < 0.05


def test_summary_fields(plan):
    s = plan.summary
    assert s["field"]["area_m2"] == pytest.approx(30000.0, rel=1e-6)
    assert s["lanes"] == 8 and s["altitude_m"] == 100.0
    assert s["turns"]["radius_m"] == pytest.approx(32.19, abs=0.01) and s["turns"]["bank_ok"]
    assert s["photos"] == 8 * 11
    assert s["estimated_time_s"]["survey"] == pytest.approx(s["path_length_m"]["survey"] / 13.5, abs=0.1)
    bbox = s["bbox"]
    assert bbox["max_excursion_m"] > 10.0  # the turns go beyond the band outside the field
    assert bbox["lon_min"] < plan.home[1]


def test_every_turn_between_lanes_is_flown_at_one_bank(plan):
    # 20 m lanes and 2 R = 64.4 m: a U-turn onto a lane 60 m away swings out first and rolls from
    # one bank to the other twice; the order skips so that every turn opens to 80 m or more
    entries, exits = lane_states(plan.lanes, 10.0)
    for k in range(len(plan.lanes) - 1):
        _, reversals = dubins.lengths_and_reversals(exits[2 * k], entries[2 * (k + 1)], R)
        assert int(reversals) == 0, k
    gaps = [abs(a.start[1] - b.start[1]) for a, b in zip(plan.lanes[:-1], plan.lanes[1:], strict=True)]
    assert min(gaps) >= 2 * R
