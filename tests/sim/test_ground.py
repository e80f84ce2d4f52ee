"""The ground and the launcher: at rest on the belly the state is held exactly; the catapult fires
only when armed with throttle up and reaches its speed in its stroke; a gentle touchdown is a landing
that slides to rest, a hard one a crash with its cause."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import dynamics as dyn
from sim.airframe import load_airframe
from sim.ground import GroundModel, Launcher, stall_speed
from sim.plant import Plant, PlantConfig

MH850 = load_airframe("mh850")
HOME = (-35.36, 149.16, 584.0)


def _on_ground(**kw) -> Plant:
    return Plant(MH850, PlantConfig(start="ground", home=HOME, **kw))


def test_resting_on_the_belly_holds_the_state_exactly_level_at_home():
    # a 2 m/s headwind (the air moves to 210 deg): the aerodynamics is not valid for a tailwind at rest
    plant = _on_ground(
        heading_rad=math.radians(30.0), wind_ned=(-2.0 * math.cos(math.radians(30)), -1.0, 0.0)
    )
    start = plant.state
    rest = GroundModel().rest_height_m(MH850)
    t = plant.truth
    assert plant.resting and t.altitude_m == pytest.approx(rest) and 0.0 < rest < 0.05
    assert t.roll_rad == pytest.approx(0.0, abs=1e-12) and t.pitch_rad == pytest.approx(0.0, abs=1e-12)
    assert math.degrees(t.yaw_rad) == pytest.approx(30.0)
    for _ in range(1200):  # 60 s, unarmed throttle up and elevons moving: no launch, no creep
        t = plant.step(0.2, -0.2, 0.3, duration=0.05, armed=False)
    assert np.array_equal(plant.state, start) and np.all(np.isfinite(plant.state))
    assert plant.launches == 0 and not t.crashed
    # the accelerometer reads the ground's support: 1 g up
    assert t.specific_force_mps2[2] == pytest.approx(-9.80665, rel=2e-2)  # (plus the headwind's lift)


def test_launcher_fires_when_armed_with_throttle_and_reaches_its_speed_on_the_heading():
    plant = _on_ground(heading_rad=math.radians(90.0))
    plant.step(0.0, 0.0, 0.4, duration=0.05, armed=True)  # throttle below the launcher's cue
    assert plant.launches == 0 and plant.resting
    launch = Launcher()
    speed = launch.speed_factor * stall_speed(MH850, HOME[2] + plant.truth.altitude_m)
    plant.step(0.0, 0.0, 1.0, duration=0.05, armed=True)
    assert plant.launches == 1 and plant.launching
    for _ in range(round(launch.stroke_s / 0.05) - 1):
        t = plant.step(0.0, 0.0, 1.0, duration=0.05, armed=True)
    assert not plant.launching
    vn, ve, vd = t.velocity_ned_mps
    assert math.hypot(vn, ve, vd) == pytest.approx(speed, rel=1e-6)
    assert ve > 0 and abs(vn) < 1e-6 * speed and vd < 0  # east, up the rail
    assert 1.2 * stall_speed(MH850, HOME[2]) <= speed <= 1.4 * stall_speed(MH850, HOME[2])
    for _ in range(20):  # flies free at full power, climbing away from the ground
        t = plant.step(-0.25, -0.25, 1.0, duration=0.05, armed=True)
    assert not t.crashed and t.altitude_m > 1.0 and not plant.on_ground


def _descend(
    sink_mps: float,
    speed_mps: float = 13.0,
    pitch_deg: float = 4.0,
    elevon: float = -0.23,
    roll_deg: float = 0.0,
) -> Plant:
    """A plant 0.5 m up, sinking at ``sink_mps``, throttle off, elevons at ``elevon`` rad, until it
    rests or crashes."""
    plant = Plant(MH850, PlantConfig(altitude=1.0, home=HOME))
    x = plant._x
    x[2] = -0.5 - GroundModel().belly_depth_m
    dyn.euler_to_quat(math.radians(roll_deg), math.radians(pitch_deg), 0.0, x[6:10])
    x[3:6] = dyn.ned_to_body(x[6], x[7], x[8], x[9], speed_mps, 0.0, sink_mps)
    x[10:13] = 0.0
    for _ in range(400):
        t = plant.step(elevon, elevon, 0.0, duration=0.05)
        if t.crashed or plant.resting:
            break
    return plant


def test_a_gentle_touchdown_slides_to_rest_on_the_belly():
    plant = _descend(0.5)
    assert plant.crash is None and plant.resting and len(plant.touchdowns) == 1
    td = plant.touchdowns[0]
    assert 0.0 < td.sink_mps < GroundModel().sink_max_mps and td.ground_speed_mps > 10.0
    t = plant.truth
    assert t.velocity_ned_mps == (0.0, 0.0, 0.0) and t.north_m > td.north_m + 5.0  # it slid on
    assert t.altitude_m == pytest.approx(GroundModel().rest_height_m(MH850), abs=5e-3)
    assert abs(t.roll_rad) < math.radians(2) and abs(t.pitch_rad) < math.radians(2)
    assert "touchdown at t=" in td.describe() and "\n" not in td.describe()


@pytest.mark.parametrize(
    ("sink", "speed", "pitch", "elevon", "roll", "cause"),
    [
        (4.5, 13.0, 0.0, -0.23, 0.0, "hard touchdown"),
        (0.5, 24.0, -3.0, 0.0, 0.0, "touchdown too fast"),
        (1.0, 13.0, 4.0, -0.23, 50.0, "touchdown too steep"),
    ],
)
def test_a_touchdown_beyond_the_limits_is_a_crash_with_its_cause(sink, speed, pitch, elevon, roll, cause):
    plant = _descend(sink, speed, pitch, elevon, roll)
    assert plant.crash is not None and plant.crash.cause == f"ground contact ({cause})"
    assert plant.truth.altitude_m == 0.0 and plant.truth.velocity_ned_mps == (0.0, 0.0, 0.0)
    assert plant.touchdowns == []


def test_start_must_be_air_or_ground():
    with pytest.raises(ValueError, match="start must be one of air, ground"):
        PlantConfig(start="water").validate()


def test_sim_cli_refuses_a_bad_start_in_one_line(capsys):
    from sim.cli import main

    assert main(["--listen", "tcp:127.0.0.1:0", "--start", "water"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "start must be one of air, ground, got 'water'" in err
