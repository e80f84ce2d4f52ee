"""The flight record that lets a killed autopilot resume (autopilot/restart.py): the rule it is taken up
by, the file it is kept in (any content a reason, never an exception), and a vehicle core that writes
it on a change of home, item or arming, not on a plain tick."""

from __future__ import annotations

import json
import math
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from autopilot.build import VehicleConfig, build_vehicle, flight_saver
from autopilot.modes import Mode
from autopilot.restart import FlightRecord, parse, resume
from mavwire.dialect import mav
from tests.autopilot.core_flight import Flight
from tests.fuzz import fuzz_settings, json_values, one_line

HOME = (45.0, 8.0, 100.0)
RECORD = FlightRecord(HOME, 5, True, 120.0, speed_mps=15.0, camera_m=8.3)


def _resume(record=RECORD, time_s=130.0, alt=200.0, speed=13.5, mode=0):
    return resume(record, time_s, alt, speed, 0.5, 1.0, mode)


def test_an_armed_flight_resumes_in_the_mode_restart_mode_names():
    for code, mode in ((0, Mode.RTL), (1, Mode.LOITER), (2, Mode.AUTO)):
        taken = _resume(mode=code)
        assert (taken.home, taken.seq, taken.fly_in) == (HOME, 5, mode)
        assert (taken.speed_mps, taken.camera_m) == (15.0, 8.3)


def test_no_resume_without_a_record_a_home_arming_or_from_an_earlier_plant_clock():
    assert _resume(record=None) is None
    assert _resume(record=FlightRecord(None, 0, True, 0.0)) is None
    assert _resume(record=FlightRecord(HOME, 5, False, 120.0)) is None  # disarmed: home set again
    assert _resume(time_s=119.9) is None  # a new plant (sim restarted): another flight


def test_an_aircraft_at_rest_on_the_ground_keeps_home_and_item_but_stays_disarmed():
    taken = _resume(alt=HOME[2] + 0.2, speed=0.3)
    assert (taken.home, taken.seq, taken.fly_in) == (HOME, 5, None)
    assert _resume(alt=HOME[2] + 0.2, speed=5.0).fly_in is Mode.RTL  # low but moving: flying


def test_a_record_reads_back_what_it_wrote():
    assert parse(RECORD.to_text(), Path("f.json")) == (RECORD, "")


@fuzz_settings(300)
@given(
    text=st.one_of(
        st.text(max_size=200),
        json_values.map(repr),
        st.fixed_dictionaries(
            {"format": st.just("cropwing-flight-1"), "home": json_values, "seq": json_values,
             "armed": json_values, "time_s": json_values, "speed_mps": json_values, "camera_m": json_values}
        ).map(lambda d: json.dumps(d, default=str)),
    )
)  # fmt: skip
def test_any_flight_file_text_gives_a_record_or_one_line_reason(text):
    record, reason = parse(text, Path("flight.json"))
    assert (record is None) == bool(reason)
    if reason:
        assert one_line(reason) and "flight.json" in reason
    else:
        assert record.home is None or all(math.isfinite(v) for v in record.home)
        assert record.seq >= 0 and record.time_s >= 0


def test_garbage_in_the_flight_file_warns_and_the_vehicle_starts_afresh(tmp_path):
    path = tmp_path / "flight.json"
    path.write_bytes(b"\xff\xfe garbage \x00")
    warnings = []
    vehicle = build_vehicle(VehicleConfig(controller="pid", flight_path=path), warnings.append)
    assert vehicle.commander.mode == Mode.MANUAL and not vehicle.commander.armed
    assert any("flight file" in w and "starting afresh" in w for w in warnings)


def _inode(path: Path) -> int:
    return path.stat().st_ino  # each atomic write renames a new file over the old one


def test_the_flight_file_is_written_on_home_arming_and_item_changes_not_on_ticks(tmp_path):
    path = tmp_path / "flight.json"
    flight = Flight(flight_path=path)
    assert path.is_file(), "home set at the first tick is written"
    first = _inode(path)
    for _ in range(200):
        flight.tick()
    assert _inode(path) == first, "plain ticks do not write"
    flight.send(
        mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    )
    assert flight.vehicle.commander.armed
    record, reason = parse(path.read_text(), path)
    assert reason == "" and record.armed and _inode(path) != first
    home = flight.vehicle.frame
    assert record.home == (home.lat_deg, home.lon_deg, home.alt_m)


def test_a_flight_file_that_cannot_be_written_is_told_once_and_the_flight_goes_on(tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the state folder should be")
    warnings = []
    save = flight_saver(blocker / "flight.json", warnings.append)
    save(RECORD)
    save(FlightRecord(HOME, 6, True, 130.0))
    assert len(warnings) == 1 and "cannot write" in warnings[0] and "flight.json" in warnings[0]
