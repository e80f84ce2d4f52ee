"""Mission item 0 by identity, and the sortie commands (loiter, pause/continue, landing-sequence
marker, servo, camera, region of interest, flight termination) as mission items and as
COMMAND_LONG, on the vehicle core fed a synthetic aircraft flying north."""

from __future__ import annotations

import math

from autopilot.guidance import Orbit
from autopilot.mavlink import telemetry as tm
from autopilot.modes import Identity, Mode
from autopilot.termination import TERMINATED_OUTPUT
from mavwire.dialect import mav
from mavwire.mission import MissionItem
from tests.autopilot.core_flight import Flight
from tests.autopilot.mission_items import wp


def _home(flight) -> MissionItem:
    """Home as MAVSDK's QGC import puts it at seq 0: a waypoint in frame 5 (AMSL) at ground level."""
    f = flight.vehicle.frame
    return MissionItem(0, 5, 16, 0, 1, 0, 0, 0, 0, round(f.lat_deg * 1e7), round(f.lon_deg * 1e7), f.alt_m)


def _do(seq, command, p1=0.0, p2=0.0, x=0) -> MissionItem:
    return MissionItem(seq, 2, command, 0, 1, p1, p2, 0.0, 0.0, x, 0, 0.0)


def _command(flight, command, p1=0.0, p2=0.0, p5=0.0) -> int:
    flight.send(mav.MAVLink_command_long_message(1, 1, command, 0, p1, p2, 0, 0, p5, 0, 0))
    return [m for m in flight.sent if m.get_type() == "COMMAND_ACK" and m.command == command][-1].result


def _fly_auto(flight, items, ticks: int) -> list[int]:
    assert flight.upload(items) == mav.MAV_MISSION_ACCEPTED
    flight.arm()
    assert _command(flight, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_ACCEPTED
    for _ in range(ticks):
        flight.tick()
    return [m.seq for m in flight.sent if m.get_type() == "MISSION_ITEM_REACHED"]


def _texts(flight) -> str:
    """Every STATUSTEXT sent, chunks joined (a long text comes in 50-character chunks)."""
    return "".join(m.text for m in flight.sent if m.get_type() == "STATUSTEXT")


def test_seq_0_is_home_under_ardupilot_and_flown_under_px4():
    ap = Flight()
    reached = _fly_auto(ap, [_home(ap), wp(1, 30, 0), wp(2, 2000, 0)], 60)  # 3 s, 40 m north
    assert reached == [1] and ap.vehicle.navigator.mission.seq == 2
    assert ap.vehicle.navigator.target.alt_m == 100.0  # wp 2, not home's ground level
    px4 = Flight(identity=Identity.PX4)
    assert px4.upload([_home(px4), wp(1, 30, 0), wp(2, 2000, 0)]) == mav.MAV_MISSION_ACCEPTED
    px4.arm()
    assert _command(px4, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_ACCEPTED
    assert px4.vehicle.navigator.mission.seq == 0  # PX4: seq 0 is the first item flown
    assert math.isclose(px4.vehicle.navigator.mission.items[0].alt_m, 0.0, abs_tol=1e-6)  # the ground
    px4.tick()
    assert [m.seq for m in px4.sent if m.get_type() == "MISSION_ITEM_REACHED"] == [0]


def test_servo_camera_land_start_and_termination_items_run_in_a_mission():
    flight = Flight()
    items = [
        _home(flight),
        _do(1, mav.MAV_CMD_DO_SET_SERVO, 5, 1900),
        _do(2, mav.MAV_CMD_DO_DIGICAM_CONTROL, x=1),
        _do(3, mav.MAV_CMD_DO_LAND_START),
        wp(4, 30, 0),
        _do(5, mav.MAV_CMD_DO_FLIGHTTERMINATION, 1),
        wp(6, 2000, 0),
    ]
    reached = _fly_auto(flight, items, 60)
    assert reached == [1, 2, 3, 4, 5]
    raw = tm.build(tm.SERVO_OUTPUT_RAW, flight.vehicle.snapshot())
    assert raw.servo5_raw == 1900 and raw.servo4_raw == 1000  # the servo set, throttle off
    assert sum(m.get_type() == "CAMERA_FEEDBACK" for m in flight.sent) == 1
    assert flight.vehicle.actuators == TERMINATED_OUTPUT and flight.vehicle.commander.armed
    assert "flight termination: throttle off, surfaces neutral" in _texts(flight)


def test_bad_servo_and_roi_items_are_refused_at_upload_and_keep_the_mission():
    flight = Flight()
    good = [_home(flight), wp(1, 30, 0)]
    assert flight.upload(good) == mav.MAV_MISSION_ACCEPTED
    flying_servo = [*good, _do(2, mav.MAV_CMD_DO_SET_SERVO, 1, 1500)]
    assert flight.upload(flying_servo) == mav.MAV_MISSION_INVALID_PARAM1
    roi = MissionItem(2, 3, mav.MAV_CMD_DO_SET_ROI_LOCATION, 0, 1, 0, 0, 0, 0, good[1].x, good[1].y, 0.0)
    assert flight.upload([*good, roi]) == mav.MAV_MISSION_UNSUPPORTED
    stored = flight.vehicle.store.items
    assert len(stored) == 2 and all(a.same_as(b) for a, b in zip(stored, good, strict=True))
    assert "servo 1 drives the flight" in _texts(flight)


def test_pause_continue_loiter_land_start_servo_camera_roi_and_termination_commands():
    flight = Flight()
    items = [_home(flight), wp(1, 60, 0), _do(2, mav.MAV_CMD_DO_LAND_START), wp(3, 5000, 0)]
    _fly_auto(flight, items, 1)
    v = flight.vehicle
    assert _command(flight, mav.MAV_CMD_DO_PAUSE_CONTINUE, 0) == mav.MAV_RESULT_ACCEPTED
    assert isinstance(v.navigator.target.path, Orbit) and v.commander.mode == Mode.AUTO
    assert v.mission_state()[0] == mav.MISSION_STATE_PAUSED
    for _ in range(100):  # 67 m north: past wp 1, which a paused mission does not reach
        flight.tick()
    assert v.navigator.mission.seq == 1
    assert _command(flight, mav.MAV_CMD_DO_PAUSE_CONTINUE, 1) == mav.MAV_RESULT_ACCEPTED
    flight.tick()
    assert v.navigator.mission.seq == 3 and v.mission_state()[0] == mav.MISSION_STATE_ACTIVE
    assert _command(flight, mav.MAV_CMD_NAV_LOITER_UNLIM) == mav.MAV_RESULT_ACCEPTED
    assert v.commander.mode == Mode.LOITER
    v.set_current(1)
    assert _command(flight, mav.MAV_CMD_DO_LAND_START) == mav.MAV_RESULT_ACCEPTED
    assert v.commander.mode == Mode.AUTO and v.navigator.mission.seq == 3  # the marker, then on
    assert _command(flight, mav.MAV_CMD_DO_SET_SERVO, 2, 1500) == mav.MAV_RESULT_DENIED
    assert _command(flight, mav.MAV_CMD_DO_SET_SERVO, 6, 1200) == mav.MAV_RESULT_ACCEPTED
    assert tm.build(tm.SERVO_OUTPUT_RAW, v.snapshot()).servo6_raw == 1200
    shots = sum(m.get_type() == "CAMERA_FEEDBACK" for m in flight.sent)
    assert _command(flight, mav.MAV_CMD_DO_DIGICAM_CONTROL, p5=1) == mav.MAV_RESULT_ACCEPTED
    flight.tick()
    assert sum(m.get_type() == "CAMERA_FEEDBACK" for m in flight.sent) == shots + 1
    assert _command(flight, mav.MAV_CMD_DO_SET_ROI_LOCATION) == mav.MAV_RESULT_UNSUPPORTED
    assert "region of interest" in _texts(flight)
    assert _command(flight, mav.MAV_CMD_DO_FLIGHTTERMINATION, 1) == mav.MAV_RESULT_ACCEPTED
    flight.tick()
    assert v.actuators == TERMINATED_OUTPUT


def test_a_jump_to_home_goes_on_at_seq_1_and_home_alone_is_complete_at_once():
    from autopilot.navigator.commands.base import NavItem, StepInput
    from autopilot.navigator.mission import MissionRun

    def placed(items):
        return [NavItem(it, 0.0, 0.0, it.z) for it in items]

    home = MissionItem(0, 0, 16, 1, 1, 0, 0, 0, 0, 450000000, 80000000, 100.0)
    jump = _do(2, mav.MAV_CMD_DO_JUMP, 0, 1)  # back to seq 0 once
    run = MissionRun(home_slot=True)
    run.load(placed([home, _do(1, mav.MAV_CMD_DO_CHANGE_SPEED, 0, 15.0), jump, wp(3, 0, 0)]))
    first = run.start(0, (0.0, 0.0), 100.0)
    assert first.reached == [1, 2, 1, 2] and run.seq == 3 and first.effects.speed_mps == 15.0
    alone = MissionRun(home_slot=True)
    alone.load(placed([home]))
    assert alone.start(0, (0.0, 0.0), 100.0).complete
    target, step = alone.step(StepInput((0.0, 0.0), 100.0, 0.0, 0.0, 10.0, 60.0))
    assert target is None and step.reached == []  # home is never flown
