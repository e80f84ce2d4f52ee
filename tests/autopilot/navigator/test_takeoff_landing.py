"""Take-off and landing as the navigator flies them (pure): launch then climb-out at the item's
pitch; the landing's glide path, flare, roll-out, landed and the auto-disarm after the delay; the
commander's landed state and crash rule around them."""

from __future__ import annotations

import math

import pytest

from autopilot.commander import Commander
from autopilot.navigator.commands.base import NavItem, StepInput
from autopilot.navigator.mission import MissionRun
from autopilot.navigator.phases import Phase
from autopilot.params import Params
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.mission_items import FRAME

PARAMS = Params()


def _step(pos, alt, speed, t, course=0.0):
    return StepInput(pos, alt, course, t, 10.0, 60.0, speed, PARAMS)


def _run(items):
    run = MissionRun()
    run.load(
        [
            NavItem(
                it, *(FRAME.to_ned(it.lat_deg, it.lon_deg, FRAME.alt_m)[:2] if it.x else (0.0, 0.0)), it.z
            )
            for it in items
        ]
    )
    run.start(0, (0.0, 0.0), 0.0)
    return run


def _takeoff(pitch_deg=12.0, alt=30.0):
    return MissionItem(0, 3, mav.MAV_CMD_NAV_TAKEOFF, 0, 1, pitch_deg, 0, 0, math.nan, 0, 0, alt)


def test_takeoff_on_the_ground_launches_then_climbs_out_at_the_item_pitch():
    run = _run([_takeoff()])
    target, ev = run.step(_step((0.0, 0.0), 0.0, 0.0, 0.0))
    assert target.phase is Phase.LAUNCH and not ev.reached
    target, _ = run.step(_step((1.0, 0.0), 0.3, PARAMS["TKOFF_THR_MINSPD"] - 0.5, 0.3))
    assert target.phase is Phase.LAUNCH
    target, _ = run.step(_step((3.0, 0.0), 0.5, 12.0, 0.5, course=0.2))
    assert target.phase is Phase.CLIMB and target.pitch_rad == pytest.approx(math.radians(12.0))
    assert target.alt_m == 30.0 and target.path.a == (3.0, 0.0)  # the course hold from the release
    assert math.atan2(target.path.b[1] - 0.0, target.path.b[0] - 3.0) == pytest.approx(0.2)
    _, ev = run.step(_step((200.0, 40.0), 26.0, 13.0, 20.0, course=0.2))
    assert not ev.reached
    _, ev = run.step(_step((210.0, 42.0), 27.5, 13.0, 21.0, course=0.2))
    assert ev.reached == [0] and ev.complete


def test_takeoff_item_without_a_pitch_flies_tkoff_lvl_pitch_and_refuses_a_bad_one():
    run = _run([_takeoff(pitch_deg=0.0)])
    target, _ = run.step(_step((0.0, 0.0), 50.0, 13.5, 0.0))  # airborne already: the climb-out alone
    assert target.phase is Phase.CLIMB and target.pitch_rad == pytest.approx(
        math.radians(PARAMS["TKOFF_LVL_PITCH"])
    )
    from autopilot.navigator.commands.takeoff import Takeoff

    bad = MissionItem(3, 3, mav.MAV_CMD_NAV_TAKEOFF, 0, 1, 60.0, 0, 0, 0, 0, 0, 30.0)
    result, reason = Takeoff().check(bad)
    assert result == mav.MAV_MISSION_INVALID_PARAM1 and "item 3" in reason and "60" in reason


def test_landing_glides_flares_rolls_out_and_completes_after_the_disarm_delay():
    north_of_home = FRAME.to_geodetic(400.0, 0.0, 0.0)
    land = MissionItem(
        0,
        3,
        mav.MAV_CMD_NAV_LAND,
        0,
        1,
        0,
        0,
        0,
        0,
        round(north_of_home[0] * 1e7),
        round(north_of_home[1] * 1e7),
        0.0,
    )
    run = _run([land])
    run.prev_point = (0.0, 0.0)
    target, _ = run.step(_step((0.0, 0.0), 40.0, 13.0, 0.0))
    assert target.phase is Phase.APPROACH and target.alt_m == pytest.approx(40.0, abs=0.1)
    assert target.airspeed_mps == PARAMS["LAND_ARSPD"] and target.pitch_rad is None
    target, _ = run.step(_step((200.0, 0.0), 20.0, 13.0, 15.0))
    assert target.phase is Phase.APPROACH and target.alt_m == pytest.approx(20.0, abs=0.2)  # halfway down
    flare_h = PARAMS["LAND_FLARE_ALT"] - 0.05
    target, _ = run.step(_step((380.0, 0.0), 3.0, 13.0, 28.0))
    assert target.phase is Phase.APPROACH  # above the flare height
    target, _ = run.step(_step((390.0, 0.0), flare_h, 13.0, 29.0))
    assert target.phase is Phase.FLARE and target.pitch_rad == pytest.approx(
        math.radians(PARAMS["LAND_PITCH_DEG"])
    )
    target, _ = run.step(_step((393.0, 0.0), flare_h - 0.2, 12.0, 29.5))
    assert target.alt_m == pytest.approx(flare_h - 0.5 * PARAMS["LAND_FLARE_SINK"], abs=1e-9)  # the ramp
    assert target.phase is Phase.FLARE
    target, _ = run.step(_step((395.0, 0.0), 0.1, 11.0, 31.0))
    assert target.phase is Phase.ROLLOUT
    target, _ = run.step(_step((405.0, 0.0), 0.0, 0.5, 33.0))
    assert target.phase is Phase.LANDED
    _, ev = run.step(_step((405.0, 0.0), 0.0, 0.0, 33.0 + PARAMS["LAND_DISARMDELAY"] - 0.1))
    assert not ev.complete
    _, ev = run.step(_step((405.0, 0.0), 0.0, 0.0, 33.0 + PARAMS["LAND_DISARMDELAY"]))
    assert ev.complete and ev.landed and ev.reached == [0]


def test_landed_state_and_crash_rule_through_a_flight():
    c = Commander()
    assert c.landed_state(None, has_estimate=False) == mav.MAV_LANDED_STATE_UNDEFINED
    c.track_ground(0.0, 0.0, 0.5)
    assert c.landed_state(None, True) == mav.MAV_LANDED_STATE_ON_GROUND
    c.armed = True
    assert c.landed_state(Phase.LAUNCH, True) == mav.MAV_LANDED_STATE_TAKEOFF
    # armed at rest on the ground before the launch: no crash
    assert not c.check_crash(0.0, 0.0, 0.5, expect_ground=True)
    assert not c.check_crash(0.0, 0.0, 0.5, expect_ground=False)  # never airborne yet
    c.track_ground(5.0, 13.0, 0.5)
    assert c.landed_state(None, True) == mav.MAV_LANDED_STATE_IN_AIR
    assert c.landed_state(Phase.APPROACH, True) == mav.MAV_LANDED_STATE_LANDING
    # a roll-out slowing on the belly is a landing, then at rest it is on the ground
    for speed in (11.0, 10.8, 5.0, 0.5):
        assert not c.check_crash(0.0, speed, 0.5, expect_ground=True)
        c.track_ground(0.0, speed, 0.5)
    assert c.landed_state(Phase.LANDED, True) == mav.MAV_LANDED_STATE_ON_GROUND and not c.crashed


def test_an_impact_stop_is_a_crash_even_in_a_landing():
    c = Commander()
    c.armed = True
    c.track_ground(30.0, 13.0, 0.5)
    assert not c.check_crash(0.2, 12.0, 0.5, expect_ground=True)
    assert c.check_crash(0.0, 0.0, 0.5, expect_ground=True)  # 12 m/s to rest in one tick
    assert c.crashed and not c.armed and c.landed_state(Phase.ROLLOUT, True) == mav.MAV_LANDED_STATE_ON_GROUND


def test_touching_down_outside_a_landing_is_a_crash_once_at_rest():
    c = Commander()
    c.armed = True
    c.track_ground(30.0, 13.0, 0.5)
    assert not c.check_crash(0.0, 3.0, 0.5)
    assert c.check_crash(0.0, 0.4, 0.5)
