"""Envelope protection: underspeed, low height and over-bank recoveries win over the mission's setpoint,
in the order airspeed > height > bank > path, each with its hysteresis; parameters named and ranged;
and in flight, for every controller, the recovery is what is flown."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.control.api import Setpoint, VehicleState
from autopilot.envelope import LOW, OVERBANK, UNDERSPEED, Envelope, Limits
from autopilot.params import Params
from gcs import mission_source
from gcs.sil import run_sil

LIM = Limits(
    airspeed_min_mps=9.0,
    roll_max_rad=math.radians(45),
    height_min_m=30.0,
    height_margin_m=10.0,
    cruise_mps=13.5,
)
MISSION = Setpoint(
    airspeed_mps=13.5,
    altitude_m=100.0,
    course_rad=1.0,
    roll_feedforward_rad=0.3,
    roll_limit_rad=math.radians(30),
)


def _state(airspeed=13.5, altitude=100.0, roll_deg=0.0, course=0.2) -> VehicleState:
    return VehicleState(
        time_s=0.0,
        north_m=0.0,
        east_m=0.0,
        altitude_m=altitude,
        velocity_ned_mps=(airspeed * math.cos(course), airspeed * math.sin(course), 0.0),
        roll_rad=math.radians(roll_deg),
        pitch_rad=0.0,
        yaw_rad=course,
        p_radps=0.0,
        q_radps=0.0,
        r_radps=0.0,
        airspeed_mps=airspeed,
        u_mps=airspeed,
        v_mps=0.0,
        w_mps=0.0,
        alpha_rad=0.0,
        beta_rad=0.0,
        course_rad=course,
    )


def test_inside_the_envelope_the_mission_setpoint_passes_unchanged():
    env = Envelope()
    sp, texts = env.protect(_state(), MISSION, LIM)
    assert sp == MISSION and texts == [] and not env.active


def test_the_floor_holds_outside_a_recovery_too():
    env = Envelope()
    low_mission = replace(MISSION, altitude_m=12.0)
    sp, _ = env.protect(_state(altitude=60.0), low_mission, LIM)
    # path still followed, only not below the floor plus the margin a recovery climbs to: a reference
    # at the floor itself would trigger a recovery at every gust
    assert sp.altitude_m == 40.0 and sp.course_rad == 1.0


def test_low_height_climbs_wings_level_until_floor_plus_margin():
    env = Envelope()
    sp, texts = env.protect(_state(altitude=25.0, course=0.2), Setpoint(12.0, 20.0, 1.0, 0.3), LIM)
    assert env.active == {LOW} and texts == ["envelope: low, recovering"]
    assert sp.altitude_m == 40.0 and sp.airspeed_mps == 13.5
    assert sp.course_rad == 0.2 and sp.roll_feedforward_rad == 0.0 and sp.roll_limit_rad == 0.0
    # above the floor but inside the margin: still recovering
    env.protect(_state(altitude=35.0), MISSION, LIM)
    assert env.active == {LOW}
    sp, texts = env.protect(_state(altitude=40.0), MISSION, LIM)
    assert not env.active and texts == ["envelope: low recovered"] and sp == MISSION


def test_underspeed_wins_over_height_no_climb_while_slow():
    env = Envelope()
    sp, _ = env.protect(_state(airspeed=8.5, altitude=25.0), MISSION, LIM)
    assert env.active == {UNDERSPEED, LOW}
    assert sp.airspeed_mps == pytest.approx(14.5)  # cruise + 1
    assert sp.altitude_m == 25.0  # held, not climbed: airspeed first
    sp, _ = env.protect(_state(airspeed=10.0, altitude=20.0), MISSION, LIM)
    assert UNDERSPEED in env.active  # clears only at 9 + 1.5 m/s
    assert sp.altitude_m == 25.0  # held where it began, not following the aircraft down
    sp, _ = env.protect(_state(airspeed=10.5, altitude=26.0), MISSION, LIM)
    assert (
        env.active == {LOW} and sp.altitude_m == 100.0 and sp.airspeed_mps == 13.5
    )  # the mission climbs higher


def test_over_bank_rolls_level_and_clears_ten_degrees_below_the_limit():
    env = Envelope()
    sp, _ = env.protect(_state(roll_deg=-50.0, course=2.0), MISSION, LIM)
    assert env.active == {OVERBANK} and sp.course_rad == 2.0 and sp.roll_feedforward_rad == 0.0
    assert sp.roll_limit_rad == 0.0  # wings level: the course loop may ask no bank at all
    assert sp.altitude_m == 100.0 and sp.airspeed_mps == 13.5
    env.protect(_state(roll_deg=40.0), MISSION, LIM)
    assert env.active == {OVERBANK}
    sp, _ = env.protect(_state(roll_deg=34.0), MISSION, LIM)
    assert not env.active and sp == MISSION


def test_the_course_loop_never_asks_more_bank_than_the_envelope_allows():
    env = Envelope()
    steep = replace(MISSION, roll_limit_rad=math.radians(60))
    sp, _ = env.protect(_state(), steep, LIM)
    assert not env.active and sp == replace(steep, roll_limit_rad=math.radians(45))


def test_a_zero_floor_switches_the_height_protection_off():
    lim = Limits(9.0, math.radians(45), 0.0, 10.0, 13.5)
    env = Envelope()
    sp, _ = env.protect(_state(altitude=5.0), Setpoint(13.5, 2.0, 1.0, 0.0), lim)
    assert not env.active and sp.altitude_m == 2.0


def test_limits_come_from_named_ranged_parameters():
    params = Params()
    lim = Limits.from_params(params)
    assert lim == Limits(9.0, math.radians(45.0), 30.0, 10.0, 13.5)
    params.set("ENV_HGT_MIN", 50.0)
    assert Limits.from_params(params).height_min_m == 50.0
    with pytest.raises(ValueError):
        params.set("ENV_ROLL_MAX", 90.0)


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["trmpc", "lqr", "pid"])
def test_every_controller_flies_the_recovery_over_the_mission(controller):
    """In-process flight (the core and plant `cropwing fly` runs) of the paper's survey at 100 m with
    a floor of 120 m: whichever controller flies, the low recovery climbs to the floor plus its
    margin although the mission asks for 100 m, ends once, and the height stays above the floor."""
    source = mission_source.load(None, None, None, (0.0, 0.0, 0.0))
    sil = run_sil(source.items, seed=1, controller=controller, sets={"ENV_HGT_MIN": 120.0}, max_sim_s=60.0)
    height = np.asarray(sil.alt) - source.home[2]
    texts = [m.text for m in sil.messages if m.get_type() == "STATUSTEXT" and m.text.startswith("envelope")]
    assert texts == ["envelope: low, recovering", "envelope: low recovered"]
    climbed = int(np.argmax(height >= 130.0))
    assert height[climbed] >= 130.0 and height[climbed:].min() > 120.0
