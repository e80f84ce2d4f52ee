"""Offline design: mRPI containment and tightness, terminal-set invariance, vertex stability, errors."""

import numpy as np
import pytest

from autopilot.control.artifact import load
from autopilot.control.design import sets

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
def test_mrpi_contains_sampled_trajectories_and_is_tight(name):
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
    for w in np.vstack(ws):
        e = a_k @ e + w
        peak = np.maximum(peak, np.abs(e))
        assert np.all(np.abs(e) <= ax.f_support * (1 + 1e-9)), f"{name}: error left F"
    assert np.all(peak >= 0.8 * ax.f_support), f"{name}: peaks {peak / ax.f_support}"


@pytest.mark.parametrize("name", ["lon", "lat"])
def test_terminal_set_is_positively_invariant_and_admissible(name):
    ax = AXES[name]
    a_t = ax.ad + ax.bd @ ax.k_lqr
    assert sets.is_positively_invariant(a_t, ax.hf, ax.hf_rhs)
    # every point of the terminal set satisfies the tightened state and input constraints
    rows = np.vstack([np.eye(len(ax.z_max)), -np.eye(len(ax.z_max)), ax.k_lqr, -ax.k_lqr])
    rhs = np.concatenate([ax.z_max, -ax.z_min, ax.v_max, -ax.v_min])
    for r, c in enumerate(rows):
        assert sets.row_max(c, ax.hf, ax.hf_rhs) <= rhs[r] + 1e-7


def test_robust_gain_stabilises_every_vertex():
    from autopilot.control.design.build import REFERENCE_AIRSPEED_MPS, SPREAD, TS_S
    from sim.airframe import load_airframe
    from sim.linearize import linearize

    af = load_airframe("mh850")
    for sv in (1 - SPREAD, 1 + SPREAD):
        for sm in (1 - SPREAD, 1 + SPREAD):
            for sj in (1 - SPREAD, 1 + SPREAD):
                lm = linearize(af.scaled(mass=sm, inertia=sj), airspeed=REFERENCE_AIRSPEED_MPS * sv, ts=TS_S)
                for ax, m in ((ART.lon, lm.lon), (ART.lat, lm.lat)):
                    assert max(abs(np.linalg.eigvals(m.Ad + m.Bd @ ax.k_tube))) < 1.0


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


def test_mrpi_box_matches_closed_form_for_scalar():
    # e+ = a e + w, |w| <= 1: F_inf = [-1/(1-a), 1/(1-a)].
    a = 0.8
    s, alpha = sets.mrpi_box(np.array([[a]]), np.array([1.0]), eps=1e-6)
    sup = sets.support_mrpi(np.array([[1.0]]), np.array([[a]]), np.array([1.0]), s, alpha)[0]
    assert 1 / (1 - a) <= sup <= 1 / (1 - a) + 1e-5
