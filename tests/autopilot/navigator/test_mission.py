"""The mission run: waypoints, DO_JUMP, speed and camera items, acceptance radius, take-off, loiter turns."""

from __future__ import annotations

import math

from autopilot.guidance import Orbit
from autopilot.navigator.commands.base import NavItem, StepInput
from autopilot.navigator.mission import MissionRun
from autopilot.params import Params
from mavwire.mission import MissionItem
from tests.autopilot.mission_items import FRAME, wp

PARAMS = Params()


def _step(run, north, east, alt, course, time_s, wp_radius, loiter_radius):
    """One step of an aircraft flying at cruise (13.5 m/s over the ground, so a take-off is airborne)."""
    step = StepInput((north, east), alt, course, time_s, wp_radius, loiter_radius, 13.5, PARAMS)
    target, done = run.step(step)
    return target, done


def _nav(items):
    out = []
    for it in items:
        n, e, _ = FRAME.to_ned(it.lat_deg, it.lon_deg, FRAME.alt_m) if it.x else (0.0, 0.0, 0.0)
        out.append(NavItem(it, n, e, it.z))
    return out


def test_navigator_waypoints_jump_speed_camera_and_completion():
    items = [
        wp(0, 100, 0),
        MissionItem(1, 2, 178, 0, 1, 1, 15.0, -1, 0, 0, 0, 0),
        MissionItem(2, 2, 206, 0, 1, 20.0, 0, 1, 0, 0, 0, 0),
        wp(3, 100, 100),
        MissionItem(4, 2, 177, 0, 1, 0, 1, 0, 0, 0, 0, 0),
        wp(5, 0, 0),
    ]
    nav = MissionRun()
    nav.load(_nav(items))
    ev = nav.start(0, (0.0, 0.0), 100.0)
    assert nav.seq == 0 and ev.current_changed
    reached, speeds, cams = [], [], []
    target, ev = _step(nav, 95.0, 0.0, 100.0, 0.0, 1.0, 10.0, 60.0)  # within 10 m of wp 0
    reached += ev.reached
    speeds.append(ev.effects.speed_mps)
    cams.append(ev.effects.camera_distance_m)
    assert nav.seq == 3 and reached == [0, 1, 2] and speeds == [15.0] and cams == [20.0]
    _, ev = _step(nav, 100.0, 101.0, 100.0, 0.0, 2.0, 10.0, 60.0)  # past wp 3: DO_JUMP back to 0 once
    assert ev.reached == [3, 4] and nav.seq == 0
    _, ev = _step(nav, 99.0, 0.0, 100.0, 0.0, 3.0, 10.0, 60.0)
    _, ev = _step(nav, 100.0, 100.0, 100.0, 0.0, 4.0, 10.0, 60.0)
    assert ev.reached == [3, 4] and nav.seq == 5  # the jump is used up
    _, ev = _step(nav, 0.0, 0.0, 100.0, 0.0, 5.0, 10.0, 60.0)
    assert ev.complete and nav.complete and ev.reached == [5]


def test_navigator_acceptance_radius_scales_with_the_turn():
    # ArduPilot's L1 turn distance: a waypoint the path runs straight through (a lane's start, where
    # the camera switches on) is reached at its perpendicular, a 45 deg turn at half the radius
    items = [
        wp(0, 100, 0),
        MissionItem(1, 2, 206, 0, 1, 20.0, 0, 1, 0, 0, 0, 0),
        wp(2, 200, 0),
        wp(3, 300, 100),
    ]
    nav = MissionRun()
    nav.load(_nav(items))
    nav.start(0, (0.0, 0.0), 100.0)
    _, ev = _step(nav, 95.0, 0.0, 100.0, 0.0, 1.0, 10.0, 60.0)
    assert ev.reached == [] and nav.seq == 0
    _, ev = _step(nav, 100.1, 0.0, 100.0, 0.0, 2.0, 10.0, 60.0)
    assert ev.reached == [0, 1] and ev.effects.camera_distance_m == 20.0 and nav.seq == 2
    _, ev = _step(nav, 193.0, 0.0, 100.0, 0.0, 3.0, 10.0, 60.0)  # 7 m before a 45 deg turn: not yet
    assert ev.reached == []
    _, ev = _step(nav, 196.0, 0.0, 100.0, 0.0, 4.0, 10.0, 60.0)  # 4 m: within half the radius
    assert ev.reached == [2] and nav.seq == 3


def test_navigator_takeoff_and_loiter_turns():
    items = [MissionItem(0, 3, 22, 0, 1, 0, 0, 0, math.nan, 0, 0, 120.0), wp(1, 0, 0, cmd=18, radius=0)]
    items[1] = MissionItem(1, 3, 18, 0, 1, 1.0, 0, 50.0, 0, items[1].x, items[1].y, 120.0)
    nav = MissionRun()
    nav.load(_nav(items))
    nav.start(0, (0.0, -200.0), 100.0)
    target, ev = _step(nav, 0.0, -200.0, 100.0, 0.0, 0.0, 10.0, 60.0)
    assert nav.seq == 0 and target.alt_m == 120.0
    _, ev = _step(nav, 0.0, -190.0, 118.0, 0.0, 1.0, 10.0, 60.0)
    assert ev.reached == [0] and nav.seq == 1
    # one full clockwise turn on the 50 m circle
    done = False
    for k in range(0, 75):
        a = math.radians(5 * k)
        target, ev = _step(nav, 50 * math.cos(a), 50 * math.sin(a), 120.0, 0.0, 2.0 + k, 10.0, 60.0)
        if ev.complete:
            done = k
            break
        assert isinstance(target.path, Orbit) and target.path.radius == 50.0
    assert done in (72, 73)
