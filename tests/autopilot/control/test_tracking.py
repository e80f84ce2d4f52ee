"""The lateral target clamp of autopilot/control/tracking.py: every lateral target the tracking hands
the QP lies in the design's Theta_lat (target_rows, target_rhs; design/terminal.py), the set its
terminal set holds for; targets already in Theta are not touched, and the clamp gives up no more
roll than it must. Also: the one-product tick arithmetic equals the per-axis reference formulas."""

import math

import numpy as np
import pytest

from autopilot.control.api import VehicleState
from autopilot.control.artifact import load
from autopilot.control.tracking import PHI_INDEX, ROLL_CLAMP_TOL_RAD, DisturbanceEstimator, Tracking
from tests.autopilot.control.closedloop import trim_state

ART = load()
LAT = ART.lat


def _in_theta(target: np.ndarray) -> bool:
    return bool(np.all(LAT.target_rows @ target <= LAT.target_rhs + 1e-12))


def _roll_bound() -> float:
    """Theta_lat's roll bound from its rows on phi alone (the +e_phi box row)."""
    rows = LAT.target_rows
    unit = np.zeros(rows.shape[1])
    unit[PHI_INDEX] = 1.0
    (k,) = np.nonzero(np.all(rows == unit, axis=1))[0]
    return float(LAT.target_rhs[k])


def _level_state(roll_rad: float = 0.0) -> VehicleState:
    return trim_state(ART.trim, roll_rad=roll_rad)


def _lat_target(tracking: Tracking, roll_ref: float) -> np.ndarray:
    tg = tracking.targets(_level_state(), ART.trim.airspeed_mps, 100.0, roll_ref, ART.lon.ts_s)
    return np.r_[tg.xs_lat, tg.us_lat]


def test_a_roll_reference_beyond_theta_is_clamped_to_its_roll_bound():
    """Without a disturbance estimate, a roll beyond Theta's bound (33.5 deg on the shipped mh850
    design, below the 35 deg reference limit) flies the bound; one inside it is its own target."""
    bound = _roll_bound()
    assert bound < ART.limits.roll_limit_rad  # otherwise there is nothing to clamp
    tracking = Tracking(ART)
    for roll in (math.radians(35.0), math.radians(-40.0), bound + 1e-3):
        target = _lat_target(tracking, roll)
        assert _in_theta(target)
        assert target[PHI_INDEX] == pytest.approx(math.copysign(bound, roll), abs=1e-12)
    inside = 0.9 * bound
    target = _lat_target(tracking, inside)
    np.testing.assert_allclose(target, tracking.lateral_target(inside, np.zeros(4)), rtol=0, atol=1e-12)
    assert target[PHI_INDEX] == pytest.approx(inside, abs=1e-15)


def test_lateral_targets_under_any_estimate_are_in_theta_and_clamped_no_further_than_needed():
    """Seeded estimates up to the estimator's clip and rolls up to 40 deg: every target is in Theta;
    one that already was is unchanged; one that was not keeps the roll's sign, and a roll
    ROLL_CLAMP_TOL_RAD further would leave Theta (when d itself fits)."""
    rng = np.random.default_rng(21)
    tracking = Tracking(ART)
    limit = DisturbanceEstimator(LAT).limit
    bound = _roll_bound()
    clamped = untouched = 0
    for _ in range(300):
        d = rng.uniform(-1.0, 1.0, 4) * limit
        roll = math.radians(rng.uniform(-40.0, 40.0))
        tracking.est_lat.d = d
        target = _lat_target(tracking, roll)
        assert _in_theta(target), (d, roll, target)
        phi = min(max(roll, -bound), bound)
        unclamped = tracking.lateral_target(phi, d)
        if _in_theta(unclamped):
            np.testing.assert_allclose(target, unclamped, rtol=0, atol=1e-12)
            untouched += 1
            continue
        clamped += 1
        got = target[PHI_INDEX]
        assert got * phi >= 0.0 and abs(got) <= abs(phi)
        if _in_theta(tracking.lateral_target(0.0, d)):  # d fits: only the roll was given up
            further = got + math.copysign(2 * ROLL_CLAMP_TOL_RAD, phi)
            assert not _in_theta(tracking.lateral_target(further, d))
    assert clamped >= 20 and untouched >= 20, (clamped, untouched)


def test_the_stacked_estimator_update_is_the_per_axis_filter():
    """Tracking updates both estimators in one pass; the result is DisturbanceEstimator.update's."""
    rng = np.random.default_rng(4)
    tracking = Tracking(ART)
    ref_lon, ref_lat = DisturbanceEstimator(ART.lon), DisturbanceEstimator(LAT, tracking.est_lat.gain)
    t = ART.trim
    state = _level_state()
    tracking.targets(state, t.airspeed_mps, 100.0, 0.0, ART.lon.ts_s)
    prev_lon, prev_lat, _ = tracking.measure(state, 100.0)
    for _ in range(40):
        values = {
            "u_mps": t.u_mps + rng.uniform(-1, 1),
            "alpha_rad": t.alpha_rad + rng.uniform(-0.02, 0.02),
            "q_radps": rng.uniform(-0.2, 0.2),
            "v_mps": rng.uniform(-1, 1),
            "p_radps": rng.uniform(-0.3, 0.3),
            "roll_rad": rng.uniform(-0.4, 0.4),
            "altitude_m": 100.0 + rng.uniform(-2, 2),
        }
        state = VehicleState(**{**{k: getattr(state, k) for k in VehicleState.__slots__}, **values})
        applied = (t.throttle + rng.uniform(-0.1, 0.1), t.elevator_rad + rng.uniform(-0.05, 0.05), 0.01)
        tracking.targets(state, t.airspeed_mps, 100.0, 0.0, ART.lon.ts_s, applied=applied)
        x_lon, x_lat, _ = tracking.measure(state, 100.0)
        u_lon, u_lat = tracking.applied_deviation(applied)
        ref_lon.update(prev_lon, u_lon, x_lon)
        ref_lat.update(prev_lat, u_lat, x_lat)
        prev_lon, prev_lat = x_lon, x_lat
        np.testing.assert_allclose(tracking.d_lon, ref_lon.d, rtol=0, atol=1e-12)
        np.testing.assert_allclose(tracking.d_lat, ref_lat.d, rtol=0, atol=1e-12)
    assert np.all(ref_lon.d != 0.0) and np.any(ref_lat.d != 0.0)  # the estimates moved
