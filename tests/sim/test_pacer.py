"""The sim's pacer on a stepped clock: ``--speed F`` runs F x real time from the moment the plant
clock was last held (the autopilot holds it while disarmed), with no catch-up burst after the hold."""

from __future__ import annotations

import pytest

from sim.hil import HOLD_S, Pacer

BOARD_S = 0.05
ROUND_TRIP_S = 0.001  # wall time from a tick's send to its answer


class SteppedClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def _fly(pacer: Pacer, clock: SteppedClock, sim_s: float, ticks: int) -> float:
    """Pace ``ticks`` answered ticks from ``sim_s``; returns the sim time reached."""
    for _ in range(ticks):
        pacer.wait(sim_s, lambda: False)
        clock.now += ROUND_TRIP_S
        sim_s += BOARD_S
    return sim_s


@pytest.mark.parametrize("speed", [1.0, 4.0])
def test_flight_after_a_long_hold_runs_at_speed_not_in_a_burst(speed):
    clock = SteppedClock()
    pacer = Pacer(speed, clock, clock.sleep)
    # the first tick goes out, then the disarmed autopilot holds it: resent every second, unanswered
    for _ in range(60):
        pacer.wait(0.0, lambda: False)
        clock.now += 1.0
    armed_at = clock.now
    sim_end = _fly(pacer, clock, BOARD_S, 400)  # 20 s of flight
    flown_wall = clock.now - armed_at
    assert flown_wall == pytest.approx((sim_end - BOARD_S) / speed, abs=HOLD_S + 400 * ROUND_TRIP_S)


def test_steady_pacing_keeps_the_speed():
    clock = SteppedClock()
    pacer = Pacer(2.0, clock, clock.sleep)
    sim_end = _fly(pacer, clock, 0.0, 200)
    assert clock.now == pytest.approx((sim_end - BOARD_S) / 2.0, abs=2 * ROUND_TRIP_S)
