"""A guidance law, a mission command and a navigator mode are each one small class plus one
``register`` call: a dummy of each, registered for one test, is flown by the vehicle core."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance import LAWS, GuidanceOutput, Line, Orbit, PathTarget
from autopilot.navigator import MODES
from autopilot.navigator.base import NavMode, NavStep
from autopilot.navigator.commands import COMMANDS
from autopilot.navigator.commands.base import NavCommand, Verdict
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.core_flight import Flight


class Straight:
    """A dummy guidance law: always course 1 rad, whatever the path."""

    def __init__(self, params) -> None:
        self.params = params

    def follow(self, path, p, speed_mps, course_rad, wind_ne=(0.0, 0.0), airspeed_mps=None):
        return GuidanceOutput(1.0, 0.0, 0.0, 0.0, 0.0)


class FarCircle(NavMode):
    """A dummy mode: circle a point 500 m north of home at 150 m."""

    number = 99

    def enter(self, nav, here):
        return NavStep(PathTarget(Orbit((500.0, 0.0), 80.0), 150.0))


class FlyThrough(NavCommand):
    """A dummy NAV command (LOITER_TO_ALT's number): a line due east from where it starts, done
    after ``param1`` seconds; refuses a negative param1."""

    commands = frozenset({mav.MAV_CMD_NAV_LOITER_TO_ALT})
    started: list[int] = []

    def check(self, item):
        if item.param1 < 0:
            return mav.MAV_MISSION_INVALID_PARAM1, "negative time"
        return mav.MAV_MISSION_ACCEPTED, ""

    def start(self, run, nav, step):
        FlyThrough.started.append(nav.item.seq)
        return step.position, step.time_s

    def verify(self, run, nav, state, step):
        (n, e), t0 = state
        target = PathTarget(Line((n, e), (n, e + 1000.0)), 120.0)
        return Verdict(target, step.time_s - t0 >= nav.item.param1, step.position)


@pytest.fixture
def registered():
    """register(registry, name, entry): registered for the test, unregistered afterwards."""
    done = []

    def register(registry, name, entry):
        registry.register(name, entry)
        done.append((registry, name))

    yield register
    for registry, name in done:
        registry.unregister(name)


def test_a_registered_guidance_law_is_flown_when_selected(registered):
    registered(LAWS, "straight", Straight)
    flight = Flight(guidance="straight", sets={"GUID_LAW": 0})  # 0: the law built in
    flight.arm()
    flight.tick()
    assert isinstance(flight.vehicle.guidance, Straight)
    assert flight.vehicle.nav.nav_bearing_rad == 1.0  # the course the dummy law commanded


def test_a_registered_navigator_mode_is_flown(registered):
    registered(MODES, "far_circle", FarCircle)
    flight = Flight()
    flight.arm()
    flight.send(mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 99))
    assert flight.vehicle.commander.mode == 99
    flight.tick()
    assert flight.vehicle.navigator.target == PathTarget(Orbit((500.0, 0.0), 80.0), 150.0)
    assert flight.vehicle.nav.alt_error_m == pytest.approx(150.0 - 100.0, abs=0.5)
    texts = [m.text for m in flight.sent if m.get_type() == "STATUSTEXT"]
    assert "mode FAR_CIRCLE" in texts


def _mission(home, dummy_param1: float) -> list[MissionItem]:
    def wp(seq, north, east):
        lat, lon, _ = home.to_geodetic(north, east, 0.0)
        return MissionItem(
            seq, 3, 16, 0, 1, 0.0, 10.0, 0.0, math.nan, round(lat * 1e7), round(lon * 1e7), 100.0
        )

    dummy = MissionItem(1, 3, mav.MAV_CMD_NAV_LOITER_TO_ALT, 0, 1, dummy_param1, 0, 0, 0, 0, 0, 120.0)
    return [wp(0, 30.0, 0.0), dummy, wp(2, 2000.0, 0.0)]


def test_a_registered_mission_command_is_validated_and_run(registered):
    flight = Flight()
    items = _mission(flight.vehicle.frame, 1.0)
    assert flight.upload(items) == mav.MAV_MISSION_UNSUPPORTED  # a NAV command nobody flies
    registered(COMMANDS, "fly_through", FlyThrough())
    assert flight.upload(_mission(flight.vehicle.frame, -1.0)) == mav.MAV_MISSION_INVALID_PARAM1
    assert flight.upload(items) == mav.MAV_MISSION_ACCEPTED
    flight.send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 10, 0, 0, 0, 0, 0))
    flight.arm()
    FlyThrough.started.clear()
    for _ in range(200):  # 10 s: 1 s of the dummy (seq 0 is ArduPilot's home, not flown), then wp 2
        flight.tick()
    reached = [m.seq for m in flight.sent if m.get_type() == "MISSION_ITEM_REACHED"]
    assert FlyThrough.started == [1] and reached[:1] == [1]
    assert flight.vehicle.navigator.mission.seq == 2
