"""Telemetry: scheduling on the HIL clock with a wall-clock cap, and what the builders report."""

from __future__ import annotations

import pytest

from autopilot.estimator import Estimate
from autopilot.mavlink import telemetry as tm
from autopilot.mavlink.telemetry import Snapshot, StreamSet
from autopilot.modes import Identity, Mode
from mavwire.dialect import mav
from tests.autopilot.test_envelope import _state


def test_stream_rates_follow_sim_time_with_a_wall_cap():
    s = StreamSet()
    s.intervals = {33: 0.1}
    assert s.due(0.0, 0.0, 50.0) == [33]
    assert s.due(0.05, 0.001, 50.0) == []  # too soon on both clocks
    assert s.due(0.2, 0.005, 50.0) == []  # due on sim time, but the wall cap (20 ms) holds it
    assert s.due(0.3, 0.03, 50.0) == [33]
    assert s.due(0.3, 0.2, 50.0) == [33]  # sim time frozen: the wall clock keeps it going
    assert s.set_interval(33, -1) and s.due(10.0, 10.0, 50.0) == []


def _snapshot(wind_ned=(0.0, 0.0, 0.0), armed_unix_s=None):
    estimate = Estimate(_state(), 45.0, 8.0, 300.0, wind_ned)
    return Snapshot(
        time_s=12.5,
        identity=Identity.ARDUPILOT,
        mode=Mode.LOITER,
        armed=armed_unix_s is not None,
        estimate=estimate,
        home=(45.0, 8.0, 200.0),
        plant_ok=True,
        armed_unix_s=armed_unix_s,
    )


def test_sys_status_claims_no_fence_but_reports_it_unbreached():
    m = tm.build(tm.SYS_STATUS, _snapshot())
    fence = mav.MAV_SYS_STATUS_GEOFENCE
    assert not m.onboard_control_sensors_present & fence and not m.onboard_control_sensors_enabled & fence
    assert m.onboard_control_sensors_health & fence  # ArduPilot: healthy unless breached


def test_wind_messages_follow_the_estimate_and_flight_information_the_arming_time():
    snap = _snapshot(wind_ned=(0.0, -5.0, 0.0), armed_unix_s=1_700_000_000.5)  # air moving west
    wind = tm.build(tm.WIND, snap)
    assert wind.direction == pytest.approx(90.0) and wind.speed == pytest.approx(5.0)  # from the east
    cov = tm.build(tm.WIND_COV, snap)
    assert (cov.wind_x, cov.wind_y, cov.wind_alt) == pytest.approx((0.0, -5.0, 300.0))
    info = tm.build(tm.FLIGHT_INFORMATION, snap)
    assert info.arming_time_utc == 1_700_000_000_500_000 and info.time_boot_ms == 12_500
    assert tm.build(tm.FLIGHT_INFORMATION, _snapshot()).arming_time_utc == 0
