"""Ground and crash: the plant knows the ground (home altitude, flat); contact is recorded once with
time, place and speeds; a state no HIL message can carry is a crash too; the sim keeps serving."""

from __future__ import annotations

import dataclasses
import math

import pytest

from sim.airframe import load_airframe
from sim.hil import Lockstep
from sim.plant import Plant, PlantConfig

MH850 = load_airframe("mh850")
DIVE = (math.radians(25), math.radians(25), 0.0)  # both elevons full trailing-edge down, no power


def _dive_until_crash(plant: Plant, max_s: float = 30.0):
    for _ in range(round(max_s / 0.05)):
        t = plant.step(*DIVE, duration=0.05)
        if t.crashed:
            return t
    raise AssertionError("no ground contact in a full-down dive")


def test_ground_contact_is_recorded_at_flight_speed_with_time_place_and_speeds():
    plant = Plant(MH850, PlantConfig(altitude=30.0, home=(-33.9, 151.2, 40.0)))
    assert plant.crash is None
    t = _dive_until_crash(plant)
    crash = plant.crash
    assert crash is not None and crash.cause == "ground contact"
    # within the board period that found it, at flight speed and descending
    assert t.time_s - 0.05 < crash.time_s <= t.time_s
    assert crash.airspeed_mps > 5.0 and crash.descent_mps > 1.0
    assert crash.lat_deg == pytest.approx(-33.9, abs=0.01) and crash.lon_deg == pytest.approx(151.2, abs=0.01)
    line = crash.describe()
    assert "\n" not in line and f"t={crash.time_s:.2f} s" in line and "ground contact" in line
    # on the ground (home altitude), at rest, and the clock still runs
    assert t.altitude_m == 0.0 and t.alt_amsl_m == pytest.approx(40.0, abs=1e-3)
    later = plant.step(0.0, 0.0, 1.0, duration=0.5)
    assert later.velocity_ned_mps == (0.0, 0.0, 0.0) and later.time_s == pytest.approx(t.time_s + 0.5)
    assert plant.crash is crash  # recorded once


class _BrokenTruthPlant(Plant):
    """A plant whose state has left every range a HIL field holds (3000 km up, 300 deg east) until it
    is declared crashed: what a diverged integration looks like to the link."""

    @property
    def truth(self):
        t = super().truth
        if t.crashed:
            return t
        return dataclasses.replace(t, alt_amsl_m=3.0e6, lon_deg=300.0)


def test_a_state_no_hil_message_can_carry_is_a_crash_not_a_struct_error():
    plant = _BrokenTruthPlant(MH850, PlantConfig())
    core = Lockstep(plant)
    data = core.make_tick()
    assert data and core.tick_usec == 0
    assert plant.crash is not None and "HIL message range" in plant.crash.cause
    assert plant.truth.crashed and plant.truth.altitude_m == 0.0


def test_sim_process_says_crash_in_one_line_and_keeps_serving(sim_process, hil_client):
    sim = sim_process(
        "--listen", "tcp:127.0.0.1:0", "--speed", "max", "--altitude", "20", "--home=-12.5,-45,300"
    )
    client = hil_client(sim.wait_ready())
    client.heartbeat()
    right, left = 1.0, 1.0  # HIL scale: full trailing-edge down (mavwire.hil)
    crashed_at = None
    for _ in range(600):
        msgs = client.next_tick()
        state = msgs[-2]
        if crashed_at is None and state.vx == 0 and state.vy == 0 and state.vz == 0:
            crashed_at = state.time_usec
        if crashed_at is not None and state.time_usec >= crashed_at + 1_000_000:
            break
        client.actuators(msgs[-1].time_usec, right, left, 0.0)
    assert crashed_at is not None, "the dive never reached the ground"
    assert state.alt == pytest.approx(300_000, abs=10)  # on the ground at home altitude, still ticking
    rc, text = sim.stop()
    lines = [ln for ln in text.splitlines() if "CRASH" in ln]
    assert rc == 0 and len(lines) == 1 and "ground contact" in lines[0]
    assert "Traceback" not in text
