"""The discrete linear models against the nonlinear plant for small doublets."""

from __future__ import annotations

import dataclasses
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
    # longitudinal: the surrogate's modes (its derivation: sim/airframes/README.md)
    assert modes["short_period"]["wn_radps"] == pytest.approx(13.35, rel=0.02)
    assert modes["phugoid"]["wn_radps"] == pytest.approx(0.94, rel=0.03)
    # lateral, with the surrogate's wingtip fins (sim/airframes/README.md)
    assert modes["roll"]["eigenvalue"][0] == pytest.approx(-9.05, rel=0.02)
    assert modes["dutch_roll"]["wn_radps"] == pytest.approx(4.94, rel=0.03)
    assert modes["dutch_roll"]["zeta"] == pytest.approx(0.094, rel=0.05)
    assert modes["spiral"]["eigenvalue"][0] == pytest.approx(0.080, rel=0.05)
    # elevator acts on q with the B&M sign: trailing edge down pitches the nose down
    assert lon.B[3, 1] < 0


def test_perturbed_parameters_change_the_model():
    base = linearize(MH850, ts=None)
    heavy = linearize(MH850.scaled(mass=1.1, inertia=1.1), ts=None)
    assert base.lon.Ad is None
    assert heavy.lon.B[3, 1] == pytest.approx(base.lon.B[3, 1] / 1.1, rel=1e-3)
    assert heavy.trim.alpha > base.trim.alpha


def _roll_zeros(lm) -> np.ndarray:
    """Zeros (1/s) of aileron -> roll angle of a lateral model (v, p, r, phi | aileron): the finite
    generalised eigenvalues of the system pencil [[A, B], [C, 0]] - s [[I, 0], [0, 0]] (the
    infinite ones come out of the QZ step as inf or as huge numbers)."""
    from scipy.linalg import eigvals

    a, b = lm.lat.A, lm.lat.B
    c = np.array([[0.0, 0.0, 0.0, 1.0]])
    pencil = np.block([[a, b], [c, np.zeros((1, 1))]])
    eye = np.zeros_like(pencil)
    eye[:4, :4] = np.eye(4)
    zeros = eigvals(pencil, eye)
    return zeros[np.abs(zeros) < 1e6]


def test_surrogate_fins_remove_the_zagi_roll_zero_in_the_right_half_plane():
    # with the Zagi's own directional derivatives the surrogate's aileron -> roll has a zero at
    # +0.67 rad/s; its fins move the zeros into the left half plane
    zagi_lateral = dataclasses.replace(MH850, lateral=load_airframe("zagi").lateral)
    before = _roll_zeros(linearize(zagi_lateral, airspeed=13.5, altitude=100.0, ts=None))
    assert np.max(before.real) == pytest.approx(0.67, abs=0.01)
    after = _roll_zeros(linearize(MH850, airspeed=13.5, altitude=100.0, ts=None))
    assert len(after) == 2 and np.all(after.real < -0.3)


def test_zagi_reproduces_the_reference_modes():
    # the Zagi's reference modes at 13.5 m/s (its data: sim/airframes/zagi.toml, B&M App. E). The
    # reference uses B&M's rho = 1.2682, ISA gives that near sea level; its trim has the signed C_D_de
    # drag while the plant uses |delta_e|, which leaves the lateral modes and the short period nearly
    # alone but not the phugoid's damping.
    modes = linearize(load_airframe("zagi"), airspeed=13.5, altitude=0.0, ts=None).modes
    assert modes["short_period"]["wn_radps"] == pytest.approx(10.3, rel=0.03)
    assert modes["short_period"]["zeta"] == pytest.approx(0.38, rel=0.05)
    assert modes["phugoid"]["wn_radps"] == pytest.approx(0.97, rel=0.05)
    assert modes["roll"]["eigenvalue"][0] == pytest.approx(-6.26, rel=0.05)
    assert modes["spiral"]["eigenvalue"][0] == pytest.approx(-0.039, rel=0.05)
    assert modes["dutch_roll"]["wn_radps"] == pytest.approx(1.19, rel=0.03)
    assert modes["dutch_roll"]["zeta"] == pytest.approx(0.055, rel=0.2)
