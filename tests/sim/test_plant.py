"""The nonlinear plant: open-loop trim hold, the coordinated turn, limits, spread, sensors, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import constants

from sim.airframe import load_airframe
from sim.plant import DEFAULT_HOME, Plant, PlantConfig

MH850 = load_airframe("mh850")


def _hold_trim(plant: Plant, seconds: float, period: float = 0.05):
    tr = plant.trim
    out = []
    for _ in range(round(seconds / period)):
        out.append(plant.step(tr.elevon_right, tr.elevon_left, tr.throttle, duration=period))
    return out


def test_starts_airborne_at_trim_above_the_field_corner_heading_north():
    p = Plant(MH850, PlantConfig())
    t = p.truth
    assert t.altitude_m == 100.0 and t.airspeed_mps == pytest.approx(13.5)
    assert t.yaw_rad == pytest.approx(0.0) and t.course_rad == pytest.approx(0.0)
    lat, lon, alt = DEFAULT_HOME
    assert alt == 130.0 and t.alt_amsl_m == pytest.approx(230.0, abs=1e-6)
    # 45 deg 22' 22.2" N, 8 deg 17' 34.3" E, less 75 m south and 100 m west
    assert lat == pytest.approx(45.372833 - 75 / 111_132, abs=2e-6)
    assert lon == pytest.approx(8.292861 - 100 / (111_320 * math.cos(math.radians(45.3728))), abs=2e-5)


def test_open_loop_from_trim_holds_altitude_and_airspeed_for_10_s():
    p = Plant(MH850, PlantConfig())
    h0, v0 = p.truth.altitude_m, p.truth.airspeed_mps
    traj = _hold_trim(p, 10.0)
    assert max(abs(t.altitude_m - h0) for t in traj) < 0.5
    assert max(abs(t.airspeed_mps - v0) for t in traj) < 0.1
    assert traj[-1].time_s == pytest.approx(10.0) and traj[-1].north_m == pytest.approx(135.0, abs=0.5)


def test_coordinated_turn_at_60_m_holds_altitude_over_a_full_circle():
    p = Plant(MH850, PlantConfig(turn_radius=60.0))
    h0 = p.truth.altitude_m
    period = 2 * math.pi * 60.0 / 13.5
    traj = _hold_trim(p, round(period / 0.05) * 0.05 + 0.05)
    assert max(abs(t.altitude_m - h0) for t in traj) < 1.0
    north = np.array([t.north_m for t in traj])
    east = np.array([t.east_m for t in traj])
    # least-squares circle through the track: x^2 + y^2 = 2 a x + 2 b y + c
    a_mat = np.column_stack([2 * north, 2 * east, np.ones_like(north)])
    (cn, ce, c), *_ = np.linalg.lstsq(a_mat, north**2 + east**2, rcond=None)
    radius = np.hypot(north - cn, east - ce)
    assert math.sqrt(c + cn**2 + ce**2) == pytest.approx(60.0, abs=1.0)
    assert np.ptp(radius) < 0.5
    assert ce > 55.0  # a right turn from heading north circles a centre to the east
    assert abs(north[-1]) < 2.0 and abs(east[-1]) < 2.0  # back where it started
    assert p.truth.roll_rad == pytest.approx(math.atan(13.5**2 / (constants.g * 60)), abs=math.radians(1))


def test_surfaces_are_limited_and_rate_limited():
    p = Plant(MH850, PlantConfig())
    t = p.step(math.radians(60), math.radians(-60), 1.7, duration=0.01)
    # 300 deg/s for 0.01 s: 3 deg from the trim deflection
    assert t.elevon_right_rad - p.trim.elevon_right == pytest.approx(math.radians(3.0))
    assert t.throttle == 1.0
    for _ in range(20):
        t = p.step(math.radians(60), math.radians(-60), -0.5, duration=0.01)
    assert t.elevon_right_rad == pytest.approx(math.radians(25)) and t.elevon_left_rad == pytest.approx(
        math.radians(-25)
    )
    assert t.throttle == 0.0
    with pytest.raises(ValueError, match="nan"):
        p.step(float("nan"), 0.0, 0.5)
    with pytest.raises(ValueError, match="0.015"):
        p.step(0.0, 0.0, 0.5, duration=0.015)


def test_positive_aileron_rolls_right():
    p = Plant(MH850, PlantConfig())
    tr = p.trim
    da = math.radians(2.0)
    t = p.step(tr.elevator + da, tr.elevator - da, tr.throttle, duration=0.3)
    assert t.p_radps > 0.05 and t.roll_rad > 0.0


def test_spread_is_seeded_bounded_and_applied_to_the_plant_only():
    draws = [Plant(MH850, PlantConfig(seed=s, spread=0.1)).spread for s in range(30)]
    for d in draws:
        for f in (d.airspeed_factor, d.mass_factor, d.inertia_factor):
            assert 0.9 <= f <= 1.1
    assert len({d.mass_factor for d in draws}) == 30
    assert max(d.mass_factor for d in draws) > 1.05 and min(d.mass_factor for d in draws) < 0.95
    p = Plant(MH850, PlantConfig(seed=7, spread=0.1))
    assert p.spread == Plant(MH850, PlantConfig(seed=7, spread=0.1)).spread
    assert p.airframe.mass_kg == pytest.approx(p.spread.mass_factor)
    assert p.airframe.jy_kgm2 == pytest.approx(MH850.jy_kgm2 * p.spread.inertia_factor)
    assert p.truth.airspeed_mps == pytest.approx(13.5 * p.spread.airspeed_factor)
    assert MH850.mass_kg == 1.0 and p.nominal is MH850


def test_steady_wind_moves_the_ground_track_not_the_airspeed():
    p = Plant(MH850, PlantConfig(wind_ned=(0.0, 3.0, 0.0)))
    traj = _hold_trim(p, 5.0)
    assert traj[-1].airspeed_mps == pytest.approx(13.5, abs=0.05)
    assert traj[-1].east_m == pytest.approx(15.0, abs=0.5)
    assert traj[-1].velocity_ned_mps[1] == pytest.approx(3.0, abs=0.1)


def test_sensors_follow_truth_with_noise_and_gps_at_10_hz():
    p = Plant(MH850, PlantConfig(seed=3))
    fixes = 0
    for k in range(40):
        tr = p.trim
        t = p.step(tr.elevon_right, tr.elevon_left, tr.throttle, duration=0.05)
        s = p.sensors
        assert s.time_usec == t.time_usec == (k + 1) * 50_000
        # level flight: the accelerometer reads -g along the body's z (tilted by theta) and no net x
        assert s.accel_mps2[2] == pytest.approx(-constants.g * math.cos(t.pitch_rad), abs=0.3)
        assert s.pressure_alt_m == pytest.approx(t.alt_amsl_m, abs=1.0)
        assert s.diff_pressure_hpa * 100 == pytest.approx(0.5 * 1.198 * 13.5**2, rel=0.03)
        assert s.gyro_radps[1] == pytest.approx(t.q_radps, abs=0.02)
        if s.gps is not None:
            fixes += 1
            assert s.time_usec % 100_000 == 0
            assert s.gps.ground_speed_mps == pytest.approx(13.5, abs=0.3)
    assert fixes == 20


def _run(seed: int, **cfg):
    p = Plant(MH850, PlantConfig(seed=seed, **cfg))
    out = []
    for k in range(60):
        d = math.radians(2.0) if k % 20 < 10 else 0.0
        p.step(p.trim.elevon_right + d, p.trim.elevon_left - d, p.trim.throttle, duration=0.05)
        out.append(p.sensors)
    return out


def test_same_seed_same_sensor_stream_different_seed_different():
    cfg = dict(turbulence="moderate", disturbance="paper", spread=0.1)
    a, b, c = _run(5, **cfg), _run(5, **cfg), _run(6, **cfg)
    assert a == b
    assert a != c


def test_ground_contact_stops_the_aircraft_without_breaking_the_plant():
    p = Plant(MH850, PlantConfig(altitude=20.0))
    for _ in range(400):
        t = p.step(math.radians(25), math.radians(25), 0.0, duration=0.05)  # full nose-down, no power
        if t.crashed:
            break
    assert t.crashed and t.altitude_m == 0.0
    later = p.step(0.0, 0.0, 1.0, duration=0.5)
    assert later.crashed and later.time_s == pytest.approx(t.time_s + 0.5)
    assert all(math.isfinite(v) for v in (later.north_m, later.airspeed_mps, later.lat_deg))
