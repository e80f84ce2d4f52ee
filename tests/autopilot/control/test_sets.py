"""Offline design: the tube S (RPI polytope around the mRPI), the terminal sets for every admissible
target (Limon et al. 2008) and Chisci's robust one, checked by LP at seeded targets -- including the
targets the tracking computes -- against the zero-target set they replace; set algorithms on known
systems; vertex stability; errors."""

import json

import numpy as np
import pytest

from autopilot.control.api import VehicleState
from autopilot.control.artifact import from_json, load, to_json
from autopilot.control.design import sets, verify
from autopilot.control.design.terminal import LAT_TARGET_FRACTION, PHI_INDEX
from autopilot.control.tracking import Tracking

ART = load()
AXES = {"lon": ART.lon, "lat": ART.lat}


def _worst_sequence(a_k: np.ndarray, w_max: np.ndarray, j: int, s: int) -> np.ndarray:
    """Vertex disturbances maximising e_j after s steps: w_{s-1-i} = wbar * sign(e_j' A_K^i)."""
    row, seq = np.eye(len(w_max))[j], []
    for _ in range(s):
        seq.append(w_max * np.sign(row))
        row = row @ a_k
    return np.array(seq[::-1])


@pytest.mark.parametrize("name", ["lon", "lat"])
def test_the_tube_holds_sampled_trajectories_and_the_mrpi_is_tight(name):
    ax = AXES[name]
    a_k = ax.ad + ax.bd @ ax.k_tube
    rng = np.random.default_rng(7)
    n = len(ax.w_max)
    # 10k steps: alternating segments of uniform and vertex (bang-bang) disturbances, then, per axis
    # and sign, the extremal vertex sequence that drives e_j to its support.
    ws = []
    for seg in range(20):
        if seg % 2:
            ws.append(rng.choice([-1.0, 1.0], size=(500, n)) * ax.w_max)
        else:
            ws.append(rng.uniform(-1, 1, size=(500, n)) * ax.w_max)
    for j in range(n):
        for sign in (1.0, -1.0):
            ws.append(sign * _worst_sequence(a_k, ax.w_max, j, ax.mrpi_s))
    e, peak = np.zeros(n), np.zeros(n)
    slack = 1e-9 * np.abs(ax.f_rows) @ ax.f_support
    for w in np.vstack(ws):
        e = a_k @ e + w
        peak = np.maximum(peak, np.abs(e))
        assert np.all(ax.f_rows @ e <= ax.f_rhs + slack), f"{name}: error left the tube S"
    mrpi = sets.support_mrpi(np.eye(n), a_k, ax.w_max, ax.mrpi_s, ax.mrpi_alpha)
    assert np.all(peak >= 0.8 * mrpi), f"{name}: peaks {peak / mrpi}"
    # S contains the mRPI outer bound's reach and is not much larger: the tightening it costs
    assert np.all(ax.f_support >= peak) and np.all(ax.f_support <= 2.0 * mrpi)


@pytest.mark.parametrize("name", ["lon", "lat"])
def test_the_tube_is_rpi_and_sets_the_tightening(name):
    ax = AXES[name]
    assert verify.tube_holds(ax) == {"tube_rpi": True, "tube_supports": True, "tightening": True}
    # the check fails for a tube a larger disturbance leaves
    from dataclasses import replace

    assert not verify.tube_holds(replace(ax, w_max=1.5 * ax.w_max))["tube_rpi"]


@pytest.mark.parametrize("name", ["lon", "lat"])
def test_terminal_sets_hold_at_sampled_targets_and_the_zero_target_set_does_not(name):
    ax = AXES[name]
    counts = verify.terminal_counts(ax, count=8, seed=11)
    assert counts["new"] == 8, counts  # invariant under A + B K_lqr and inside Z x V at every target
    # A_t Z_f + A_K^N W in Z_f, inside X - F_N, U - K F_N, wherever its slice is not empty; with
    # the measured W (version 4) the stage-wise tightening leaves it empty at some targets of Theta
    # (chisci's QP is soft there)
    assert counts["chisci"] == counts["chisci_targets"] >= 1, counts
    # what changed: version 2's set, made at the zero target and shifted, fails at some of them
    assert counts["old"] < 8, counts


def _state(trim, rng) -> VehicleState:
    d = rng.uniform(-1.0, 1.0, size=4)
    return VehicleState(
        time_s=0.0,
        north_m=0.0,
        east_m=0.0,
        altitude_m=100.0 + 3.0 * d[0],
        velocity_ned_mps=(trim.airspeed_mps, 0.0, 0.0),
        roll_rad=0.2 * d[1],
        pitch_rad=trim.theta_rad + 0.05 * d[2],
        yaw_rad=0.0,
        p_radps=0.0,
        q_radps=0.0,
        r_radps=0.0,
        airspeed_mps=trim.airspeed_mps + d[3],
        u_mps=trim.u_mps + d[3],
        v_mps=0.0,
        w_mps=trim.w_mps,
        alpha_rad=trim.alpha_rad,
        beta_rad=0.0,
        course_rad=0.0,
    )


def test_the_targets_the_tracking_computes_are_admissible_and_held():
    """Seeded references and disturbance estimates through ``Tracking.targets``: every longitudinal
    target is in Theta, and so is every lateral one inside 0.99 Z x 0.99 V (the rest are turns no
    terminal set can hold); the terminal set holds at each of them."""
    rng = np.random.default_rng(5)
    tracking = Tracking(ART)
    boxes = {name: (ax.z_max, ax.v_min, ax.v_max) for name, ax in AXES.items()}
    held = {"lon": 0, "lat": 0}
    for _ in range(6):
        tracking.est_lon.d = rng.uniform(-1, 1, 5) * tracking.est_lon.limit
        tracking.est_lat.d = rng.uniform(-0.2, 0.2, 4) * tracking.est_lat.limit
        roll = rng.uniform(-1, 1) * LAT_TARGET_FRACTION * ART.lat.z_max[PHI_INDEX]
        tg = tracking.targets(
            _state(ART.trim, rng), ART.trim.airspeed_mps + rng.uniform(-3, 3), 100.0, roll, 0.1
        )
        for name, target in (("lon", np.r_[tg.xs_lon, tg.us_lon]), ("lat", np.r_[tg.xs_lat, tg.us_lat])):
            ax = AXES[name]
            inside = np.all(ax.target_rows @ target <= ax.target_rhs + 1e-9)
            f = LAT_TARGET_FRACTION
            in_box = np.all(np.abs(target[: len(ax.z_max)]) <= f * ax.z_max) and np.all(
                (f * ax.v_min <= target[len(ax.z_max) :]) & (target[len(ax.z_max) :] <= f * ax.v_max)
            )
            assert inside or (name == "lat" and not in_box), f"{name}: target {target} outside Theta"
            if inside:
                assert all(verify.slice_holds(ax, ax.hf, ax.hf_target, ax.hf_rhs, target, boxes[name]))
                held[name] += 1
    assert held["lon"] == 6 and held["lat"] >= 4, held


def test_an_old_artifact_without_hf_target_reads_its_rows_as_shifted():
    data = json.loads(to_json(ART))
    for name in ("hf_target", "target_rows", "target_rhs", "hf_chisci", "f_rows"):
        data["lon"].pop(name)
    old = from_json(json.dumps(data)).lon
    assert old.target_rows is None and old.hf_chisci is None and old.f_rows is None
    xs, us = np.arange(1.0, 6.0), np.array([0.5, -0.25])
    shift = np.concatenate([xs, -xs, us, -us])[old.hf_source]
    assert np.allclose(old.hf_target @ np.concatenate([xs, us]), shift)


def test_robust_gain_stabilises_every_vertex():
    from autopilot.control.design.build import vertex_models

    for name, models in vertex_models("mh850").items():
        k = AXES[name].k_tube
        assert max(max(abs(np.linalg.eigvals(a + b @ k))) for a, b in models) < 1.0


def test_tightening_that_empties_a_constraint_names_it():
    with pytest.raises(sets.DesignError, match="'alpha'"):
        sets.tighten_box(
            ("u", "alpha"), np.array([-1.0, -0.1]), np.array([1.0, 0.1]), np.array([0.1, 0.2]), "state"
        )


def test_gilbert_tan_on_a_known_system():
    # z+ = 0.5 z in the box |z| <= 1: the box itself is invariant, so no rows are added (k* = 0).
    h, rhs, src, k = sets.max_invariant_set(
        np.array([[0.5]]), np.array([[1.0], [-1.0]]), np.array([1.0, 1.0])
    )
    assert k == 0 and sorted(rhs) == [1.0, 1.0] and sorted(src) == [0, 1]
    # A rotation-plus-contraction needs extra rows; the result must be invariant.
    th = 0.7
    a = 0.95 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    hc = np.vstack([np.eye(2), -np.eye(2), [[1.0, 1.0]], [[-1.0, -1.0]]])
    h, rhs, _, k = sets.max_invariant_set(a, hc, np.array([1, 1, 1, 1, 0.5, 0.5]))
    assert k >= 1 and sets.is_positively_invariant(a, h, rhs)
    # with a disturbance the robust set (Kolmanovsky-Gilbert) is robustly invariant and the nominal
    # set is not
    dist = (np.eye(2), np.array([0.005, 0.005]))
    hr, rr, _, _ = sets.max_invariant_set(a, hc, np.array([1, 1, 1, 1, 0.5, 0.5]), disturbance=dist)
    assert sets.is_positively_invariant(a, hr, rr, disturbance=dist)
    assert not sets.is_positively_invariant(a, h, rhs, disturbance=dist)
    # a disturbance no set inside the box can absorb: |w| > (1 - 0.5) for z+ = 0.5 z + w
    with pytest.raises(sets.DesignError):
        sets.max_invariant_set(
            np.array([[0.5]]), np.array([[1.0], [-1.0]]), np.ones(2), disturbance=(np.eye(1), np.array([0.6]))
        )


def test_mrpi_box_matches_closed_form_for_scalar():
    # e+ = a e + w, |w| <= 1: F_inf = [-1/(1-a), 1/(1-a)].
    a = 0.8
    s, alpha = sets.mrpi_box(np.array([[a]]), np.array([1.0]), eps=1e-6)
    sup = sets.support_mrpi(np.array([[1.0]]), np.array([[a]]), np.array([1.0]), s, alpha)[0]
    assert 1 / (1 - a) <= sup <= 1 / (1 - a) + 1e-5


def test_rpi_polytope_finds_the_minimal_interval_of_a_scalar_system():
    # e+ = 0.8 e + w, |w| <= 1: the smallest RPI interval is F_inf = [-5, 5]
    rows, rhs, _ = sets.rpi_polytope(np.array([[0.8]]), np.array([1.0]), np.array([[1.0], [-1.0]]))
    support = [sets.row_max(np.array([c]), rows, rhs) for c in (1.0, -1.0)]
    assert np.allclose(support, [5.0, 5.0], rtol=1e-6)
    # and a rotating system: the result is RPI
    th = 0.4
    a = 0.9 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    w = np.array([0.1, 0.05])
    rows, rhs, _ = sets.rpi_polytope(a, w, np.vstack([np.eye(2), -np.eye(2)]))
    assert sets.is_positively_invariant(a, rows, rhs, disturbance=(np.eye(2), w))
