"""Telemetry scheduling on the HIL clock with a wall-clock cap."""

from __future__ import annotations

from autopilot.mavlink.telemetry import StreamSet


def test_stream_rates_follow_sim_time_with_a_wall_cap():
    s = StreamSet()
    s.intervals = {33: 0.1}
    assert s.due(0.0, 0.0, 50.0) == [33]
    assert s.due(0.05, 0.001, 50.0) == []  # too soon on both clocks
    assert s.due(0.2, 0.005, 50.0) == []  # due on sim time, but the wall cap (20 ms) holds it
    assert s.due(0.3, 0.03, 50.0) == [33]
    assert s.due(0.3, 0.2, 50.0) == [33]  # sim time frozen: the wall clock keeps it going
    assert s.set_interval(33, -1) and s.due(10.0, 10.0, 50.0) == []
