"""The truth estimator: attitude, wind and air data from one truth sample."""

from __future__ import annotations

import math

import pytest

from autopilot.geo import LocalFrame


def test_estimator_recovers_alpha_and_a_steady_wind():
    from autopilot.estimator import TruthEstimator, TruthSample

    frame = LocalFrame(45.0, 8.0, 100.0)
    alpha, yaw, tas = math.radians(5.0), math.radians(30.0), 13.5
    wind = (1.0, -2.0)  # m/s north, east
    # level flight, pitch = alpha (no climb), no sideslip: air velocity along the body x-z plane
    q = (
        math.cos(yaw / 2) * math.cos(alpha / 2),
        -math.sin(yaw / 2) * math.sin(alpha / 2),
        math.cos(yaw / 2) * math.sin(alpha / 2),
        math.sin(yaw / 2) * math.cos(alpha / 2),
    )
    vel = (tas * math.cos(yaw) + wind[0], tas * math.sin(yaw) + wind[1], 0.0)
    est = TruthEstimator(seed=3)
    for k in range(200):
        sample = TruthSample(0.05 * k, q, 0.0, 0.0, 0.0, 45.0, 8.0, 200.0, vel, tas)
        out = est.update(sample, frame)
    s = out.state
    assert s.pitch_rad == pytest.approx(alpha, abs=1e-9) and s.yaw_rad == pytest.approx(yaw, abs=1e-9)
    assert out.wind_ned[:2] == pytest.approx(wind, abs=1e-6)
    assert s.alpha_rad == pytest.approx(alpha, abs=1e-6) and s.beta_rad == pytest.approx(0.0, abs=1e-6)
    assert s.airspeed_mps == pytest.approx(tas) and s.altitude_m == pytest.approx(100.0, abs=1e-6)
    noisy = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    again = TruthEstimator(seed=3, pos_sigma_m=2.0).update(sample, frame)
    assert noisy.state.north_m != s.north_m and noisy.state.north_m == again.state.north_m  # seeded
