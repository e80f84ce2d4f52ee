"""The NPFG-style law: bank-limited feed-forward from ground speed and curvature, convergence without
overshoot at every ground speed, a turn that cannot be held flown wider and recovered, continuous
references across leg switches, and bearing feasibility when the wind exceeds the airspeed."""

from __future__ import annotations

import math

import pytest
from scipy.constants import g as G

from autopilot.guidance import LAWS, Line, Orbit
from autopilot.guidance.npfg import Npfg, feasibility, ground_along
from autopilot.params import Params
from tests.autopilot.guidance.kinematic import arc_points, fly

VA = 13.5
BANK = math.radians(30.0)


def law(**sets) -> Npfg:
    params = Params()
    for name, value in sets.items():
        params.set(name, value)
    return Npfg(params)


def wind_from(speed: float, to_deg: float) -> tuple[float, float]:
    return (speed * math.cos(math.radians(to_deg)), speed * math.sin(math.radians(to_deg)))


def test_registered_and_selectable_by_parameter():
    assert LAWS["npfg"] is Npfg
    assert LAWS.code("npfg") == 2


@pytest.mark.parametrize("to_deg", [0.0, 45.0, 90.0, 180.0, 270.0])
def test_on_a_circle_at_the_planned_radius_in_wind_the_roll_stays_within_the_bank(to_deg):
    wind = wind_from(5.0, to_deg)
    radius = (VA + 5.0) ** 2 / (G * math.tan(BANK))  # the planner's ground-fixed turn, 60.4 m
    orbit = Orbit((0.0, 0.0), radius)
    guidance = law(GUID_BANK_MAX=32.0)
    rolls = []
    for k in range(72):
        phase = math.radians(5.0 * k)
        p = (radius * math.cos(phase), radius * math.sin(phase))
        course = phase + math.pi / 2.0  # clockwise
        vg, cos_crab = ground_along(VA, wind, course)
        out = guidance.follow(orbit, p, vg, course, wind, VA)
        needed = math.atan(vg**2 / (G * radius * cos_crab))
        # the bank is read a moment ahead (GUID_LEAD), where the ground speed is a little different
        assert out.roll_ff_rad == pytest.approx(needed, abs=math.radians(2.0))
        rolls.append(out.roll_ff_rad)
    assert max(rolls) <= BANK + math.radians(0.5)  # the steepest, downwind, is the planned bank
    assert max(rolls) >= BANK - math.radians(1.0)


@pytest.mark.parametrize("to_deg", [None, 0.0, 90.0, 180.0])
def test_joins_the_lane_from_an_offset_without_overshoot(to_deg):
    wind = (0.0, 0.0) if to_deg is None else wind_from(5.0, to_deg)
    lane = [(0.0, -100.0), (0.0, 2000.0)]  # east
    flown = fly(law(), lane, (-40.0, 0.0), math.pi / 2.0, 60.0, wind)
    xt = flown.xtrack
    assert xt[0] > 35.0  # starts right (south) of the lane
    assert min(xt) > -0.3  # never crosses it by more than the lane tolerance
    assert abs(xt[-1]) < 0.2
    assert max(abs(r) for r in flown.roll) <= math.radians(35.0) + 1e-9  # GUID_BANK_HARD off the path


@pytest.mark.parametrize("to_deg", [None, 90.0, 270.0])
def test_captures_an_orbit_from_afar_and_holds_it(to_deg):
    wind = (0.0, 0.0) if to_deg is None else wind_from(5.0, to_deg)
    orbit = Orbit((0.0, 0.0), 60.4)  # the radius a 5 m/s plan turns on at 30 deg
    flown = fly(law(), orbit, (-400.0, 0.0), 0.0, 120.0, wind)
    settled = flown.xtrack[-400:]  # the last 20 s: + outside the circle
    assert max(abs(x) for x in settled) < 1.5
    assert max(abs(r) for r in flown.roll) <= math.radians(35.0) + 1e-9
    assert max(abs(r) for r in flown.roll[-400:]) <= math.radians(31.0) + 1e-9  # on it: GUID_BANK_MAX


def u_turn(radius: float) -> list[tuple[float, float]]:
    """A lane east, a left U-turn of ``radius`` sampled every 30 deg, the next lane west."""
    return [(0.0, 0.0), *arc_points((radius, 300.0), radius, math.pi, -math.pi), (2 * radius, -300.0)]


def test_still_air_turn_at_the_planned_radius_is_flown_at_the_planned_bank():
    radius = VA**2 / (G * math.tan(BANK))  # 32.2 m
    flown = fly(law(), u_turn(radius), (0.0, 100.0), math.pi / 2.0, 60.0)
    turn = [abs(r) for r, leg in zip(flown.roll, flown.leg, strict=True) if 0 < leg < 6]
    assert max(turn) <= BANK + math.radians(2.0)
    lane2 = [x for x, leg in zip(flown.xtrack, flown.leg, strict=True) if leg == 7]
    assert max(abs(x) for x in lane2[-200:]) < 0.2


def test_a_turn_that_cannot_be_held_is_flown_wider_and_recovered_without_overshooting_the_lane():
    # planned for still air (32.2 m), flown with 5 m/s behind it: 47 deg of bank needed downwind
    wind = wind_from(5.0, 90.0)
    flown = fly(law(), u_turn(32.2), (0.0, 100.0), math.pi / 2.0, 80.0, wind)
    assert max(abs(r) for r in flown.roll) <= math.radians(35.0) + 1e-9  # GUID_BANK_HARD
    turn = [x for x, leg in zip(flown.xtrack, flown.leg, strict=True) if 0 < leg < 7]
    assert max(turn) > 5.0  # it did have to fly wider (outside a left turn is its right)
    lane2 = [x for x, leg in zip(flown.xtrack, flown.leg, strict=True) if leg == 7]
    assert min(lane2) > -1.0  # and came back without crossing the lane
    assert abs(lane2[-1]) < 0.3


def test_references_are_continuous_across_leg_switches():
    flown = fly(law(), u_turn(32.2), (0.0, 100.0), math.pi / 2.0, 60.0)
    steps = [abs(b - a) for a, b in zip(flown.roll_ff[:-1], flown.roll_ff[1:], strict=True)]
    switches = [i for i in range(1, len(flown.leg)) if flown.leg[i] != flown.leg[i - 1]]
    assert len(switches) >= 6
    # no jump at a switch: the feed-forward moves as smoothly there as anywhere (<= 100 deg/s)
    assert max(steps) <= math.radians(100.0) * 0.05
    assert max(abs(flown.xtrack[i] - flown.xtrack[i - 1]) for i in switches) < 0.1


def test_the_path_is_the_same_on_both_sides_of_a_switch_at_a_lane_end():
    # lane start, lane end and run-out lie on one straight (the planner's waypoints, the camera
    # switching at the lane's ends): the fillet where the turn leaves the run-out depends on the
    # straight run into it, so the law keeps the legs behind it and the path does not move when
    # the navigator moves on from the lane end to the run-out to the arc
    radius = 32.2
    turn = arc_points((radius, 210.0), radius, math.pi, -math.pi)
    waypoints = [(0.0, -10.0), (0.0, 0.0), (0.0, 200.0), *turn, (2 * radius, 200.0), (2 * radius, 0.0)]
    flown = fly(law(), waypoints, (0.0, -5.0), math.pi / 2.0, 40.0)
    switches = [i for i in range(1, len(flown.leg)) if flown.leg[i] != flown.leg[i - 1]]
    assert len(switches) >= 6
    steps = [abs(flown.xtrack[i] - flown.xtrack[i - 1]) for i in range(1, len(flown.xtrack))]
    typical = sorted(steps)[len(steps) // 2]
    assert max(abs(flown.xtrack[i] - flown.xtrack[i - 1]) for i in switches) < max(0.02, 3 * typical)


def test_feasibility_of_a_bearing():
    north = (1.0, 0.0)
    assert feasibility(VA, (0.0, 0.0), north) == 1.0
    assert feasibility(VA, (20.0, 0.0), north) == 1.0  # any wind behind the bearing
    assert feasibility(VA, (-12.0, 0.0), north) == 1.0  # a headwind below the airspeed, with margin
    assert feasibility(VA, (-16.0, 0.0), north) == 0.0  # stronger than the airspeed, against it
    assert feasibility(VA, (0.0, 14.0), north) == 0.0  # a crosswind the airspeed cannot cancel
    fading = [feasibility(VA, (0.0, w), north) for w in (11.5, 12.0, 12.5, 13.0, 13.5)]
    assert fading == sorted(fading, reverse=True) and 0.0 < fading[2] < 1.0


def test_wind_above_airspeed_against_the_path_minimises_the_drift():
    lane = Line((0.0, 0.0), (1000.0, 0.0))  # north
    wind = (-16.0, 0.0)  # from the north, stronger than the airspeed
    out = law().follow(lane, (0.0, 0.0), 2.5, math.pi, wind, VA)
    # the least drift is made heading into the wind at full airspeed: the ground course that
    # gives is downwind, at 2.5 m/s, and that is what is asked (no turn away from the wind)
    assert math.cos(out.course_rad) == pytest.approx(-1.0, abs=1e-6)
    assert out.roll_ff_rad == pytest.approx(0.0, abs=1e-9)
    # a crosswind above the airspeed: the least-drift heading, sqrt(W^2 - Va^2) b - w, gives a ground
    # course downwind but with the most progress along the path the wind allows
    w = (0.0, 16.0)
    out = law().follow(lane, (0.0, 0.0), 5.0, 0.0, w, VA)
    air = (math.sqrt(16.0**2 - VA**2), -16.0)
    norm = math.hypot(*air)
    ground = (VA * air[0] / norm + w[0], VA * air[1] / norm + w[1])
    assert out.course_rad == pytest.approx(math.atan2(ground[1], ground[0]))
    assert math.cos(out.course_rad) > 0.0  # still making way along the path
