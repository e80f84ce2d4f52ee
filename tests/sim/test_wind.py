"""Dryden turbulence (MIL-F-8785C, low altitude) and the paper's additive disturbance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import dynamics as dyn
from sim.airframe import load_airframe
from sim.plant import TURBULENCE_W20, W_LAT, W_LONG, Plant, PlantConfig, paper_disturbance


def test_mil_f_8785c_scales_at_100_m():
    su, sw, lu, lw = dyn.dryden_scales(100.0, TURBULENCE_W20["light"])
    assert (su, sw) == (pytest.approx(1.06, abs=0.01), pytest.approx(0.77, abs=0.01))
    assert (lu, lw) == (pytest.approx(262.8, abs=0.5), pytest.approx(100.0, abs=0.01))
    su, sw, _, _ = dyn.dryden_scales(100.0, TURBULENCE_W20["severe"])
    assert (su, sw) == (pytest.approx(3.19, abs=0.01), pytest.approx(2.31, abs=0.01))


def test_dryden_rms_over_10_minutes_matches_sigma():
    """10 simulated minutes at 100 Hz, V = 13.5 m/s, h = 100 m, moderate turbulence.

    One 10-minute record of a process with L_u = 263 m (correlation time ~20 s) has a sampling spread
    of about 13 % in its RMS, so the check pools 16 independently seeded 10-minute records: the pooled
    estimate is good to ~3 %, while a mis-scaled drive (e.g. plain randn, RMS ~ sigma sqrt(Ts/pi)) is
    off by more than 90 %.
    """
    w20 = TURBULENCE_W20["moderate"]
    su, sw, _, _ = dyn.dryden_scales(100.0, w20)
    n = 60_000
    sq = np.zeros(3)
    for seed in range(16):
        noise = np.random.default_rng(seed).standard_normal((n, 3))
        g, out = np.zeros(dyn.N_GUST_STATE), np.zeros(3)
        for k in range(n):
            dyn.dryden_output(g, 13.5, 100.0, w20, out)
            sq += out * out
            dyn.dryden_step(g, 13.5, 100.0, w20, 0.01, noise[k, 0], noise[k, 1], noise[k, 2])
    rms = np.sqrt(sq / (16 * n))
    assert rms[0] == pytest.approx(su, rel=0.10)
    assert rms[1] == pytest.approx(su, rel=0.10)
    assert rms[2] == pytest.approx(sw, rel=0.10)


def test_turbulent_flight_is_gusty_and_reproducible():
    af = load_airframe("mh850")

    def fly(seed):
        p = Plant(af, PlantConfig(seed=seed, turbulence="light"))
        gusts = []
        for _ in range(200):
            t = p.step(p.trim.elevon_right, p.trim.elevon_left, p.trim.throttle, duration=0.05)
            gusts.append(t.gust_body_mps)
        return np.array(gusts), p.truth

    g1, t1 = fly(2)
    g2, t2 = fly(2)
    assert np.array_equal(g1, g2) and t1 == t2
    assert 0.05 < np.abs(g1).max() < 10.0
    calm = Plant(af, PlantConfig(seed=2))
    t = calm.step(calm.trim.elevon_right, calm.trim.elevon_left, calm.trim.throttle)
    assert t.gust_body_mps == (0, 0, 0)


def test_paper_disturbance_is_uniform_within_w_long_and_w_lat():
    rng = np.random.default_rng(0)
    base = Plant(load_airframe("mh850"), PlantConfig()).state
    deltas = []
    for _ in range(2000):
        x = base.copy()
        paper_disturbance(x, rng)
        phi0, theta0, _ = dyn.quat_to_euler(*base[6:10])
        phi1, theta1, _ = dyn.quat_to_euler(*x[6:10])
        alpha0, alpha1 = math.atan2(base[5], base[3]), math.atan2(x[5], x[3])
        deltas.append(
            [
                x[3] - base[3],
                alpha1 - alpha0,
                theta1 - theta0,
                x[11] - base[11],
                base[2] - x[2],
                x[4] - base[4],
                x[10] - base[10],
                x[12] - base[12],
                phi1 - phi0,
            ]
        )
    d = np.abs(np.array(deltas))
    bounds = np.array(W_LONG + W_LAT)
    assert np.all(d.max(axis=0) <= bounds * (1 + 1e-6))
    assert np.all(d.max(axis=0) > 0.9 * bounds)  # uniform: the draws reach towards the bounds
    assert np.all(np.abs(np.mean(deltas, axis=0)) < 0.1 * bounds)


def test_paper_disturbance_enters_once_per_0_1_s():
    af = load_airframe("mh850")
    calm = Plant(af, PlantConfig(seed=4))
    noisy = Plant(af, PlantConfig(seed=4, disturbance="paper"))
    du = []
    for _ in range(40):
        a = calm.step(calm.trim.elevon_right, calm.trim.elevon_left, calm.trim.throttle, duration=0.05)
        b = noisy.step(calm.trim.elevon_right, calm.trim.elevon_left, calm.trim.throttle, duration=0.05)
        du.append(b.u_mps - a.u_mps)
    assert 0 < max(abs(v) for v in du) < 0.2
