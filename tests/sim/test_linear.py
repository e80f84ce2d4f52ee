"""The discrete linear models against the nonlinear plant for small doublets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.airframe import load_airframe
from sim.linearize import linearize
from sim.plant import Plant, PlantConfig

MH850 = load_airframe("mh850")
TS = 0.05


def _doublet(k: int, amp: float) -> float:
    return amp if k < 10 else (-amp if k < 20 else 0.0)  # 0.5 s up, 0.5 s down, then free


@pytest.fixture(scope="module")
def models():
    return linearize(MH850, airspeed=13.5, altitude=100.0, ts=TS)


def _compare(models, lateral: bool):
    # home on the ground at sea level, so the plant flies at the 100 m AMSL the models were trimmed at
    plant = Plant(MH850, PlantConfig(home=(45.0, 8.0, 0.0)))
    tr = plant.trim
    m = models.lat if lateral else models.lon
    dx = np.zeros(len(m.states))
    amp = math.radians(1.0)
    nl, lin = [], []
    for k in range(round(3.0 / TS)):
        d = _doublet(k, amp)
        if lateral:
            t = plant.step(tr.elevator + d, tr.elevator - d, tr.throttle, duration=TS)
            du = np.array([d])
            x = [t.v_mps, t.p_radps, t.r_radps, t.roll_rad]
        else:
            t = plant.step(tr.elevator + d, tr.elevator + d, tr.throttle, duration=TS)
            du = np.array([0.0, d])
            x = [t.u_mps, t.alpha_rad, t.pitch_rad, t.q_radps, t.altitude_m]
        dx = m.Ad @ dx + m.Bd @ du
        lin.append(dx.copy())
        nl.append(np.array(x) - m.x_trim)
    nl, lin = np.array(nl), np.array(lin)
    peak = np.abs(nl).max(axis=0)
    assert np.all(peak > 0)
    return np.abs(nl - lin).max(axis=0) / peak


def test_elevator_doublet_linear_tracks_nonlinear_within_5_percent(models):
    rel = _compare(models, lateral=False)
    assert np.all(rel < 0.05), dict(zip(models.lon.states, rel, strict=True))


def test_aileron_doublet_linear_tracks_nonlinear_within_5_percent(models):
    rel = _compare(models, lateral=True)
    assert np.all(rel < 0.05), dict(zip(models.lat.states, rel, strict=True))


def test_models_and_modes_of_the_surrogate(models):
    lon, lat = models.lon, models.lat
    assert lon.A.shape == (5, 5) and lon.B.shape == (5, 2) and lat.A.shape == (4, 4) and lat.B.shape == (4, 1)
    assert lon.inputs == ("throttle", "elevator") and lat.inputs == ("aileron",)
    # the ZOH model at Ts agrees with the matrix exponential of A
    from scipy.linalg import expm

    assert np.allclose(lon.Ad, expm(lon.A * TS), atol=1e-10)
    modes = models.modes
    assert modes["short_period"]["wn_radps"] == pytest.approx(13.35, rel=0.02)
    assert modes["phugoid"]["wn_radps"] == pytest.approx(0.94, rel=0.03)
    assert modes["roll"]["eigenvalue"][0] == pytest.approx(-9.05, rel=0.02)
    assert modes["dutch_roll"]["wn_radps"] == pytest.approx(1.58, rel=0.03)
    assert modes["spiral"]["eigenvalue"][0] == pytest.approx(-0.061, rel=0.05)
    # elevator acts on q with the B&M sign: trailing edge down pitches the nose down
    assert lon.B[3, 1] < 0


def test_perturbed_parameters_change_the_model():
    base = linearize(MH850, ts=None)
    heavy = linearize(MH850.scaled(mass=1.1, inertia=1.1), ts=None)
    assert base.lon.Ad is None
    assert heavy.lon.B[3, 1] == pytest.approx(base.lon.B[3, 1] / 1.1, rel=1e-3)
    assert heavy.trim.alpha > base.trim.alpha
