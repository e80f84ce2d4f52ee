"""Trim against the reference values, over the speed range, and in a turn; the trim CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from scipy import constants
from scipy.optimize import brentq

from sim.airframe import load_airframe
from sim.atmosphere import isa_density
from sim.trim import TrimError, trim


def test_mh850_trims_to_the_papers_initial_condition():
    tr = trim(load_airframe("mh850"), airspeed=13.5, altitude=100.0)
    assert math.degrees(tr.alpha) == pytest.approx(5.18, abs=0.05)
    assert math.degrees(tr.theta) == pytest.approx(5.18, abs=0.05)
    assert tr.residual < 1e-10
    assert 0 < tr.throttle < 1 and tr.elevon_right == tr.elevon_left == tr.elevator


def test_aerosonde_matches_beard_mclain_reference():
    # the book's reference values use rho = 1.2682 kg/m^3: trim at the ISA altitude with that density
    h = brentq(lambda z: isa_density(z) - 1.2682, -1000.0, 1000.0)
    tr = trim(load_airframe("aerosonde"), airspeed=25.0, altitude=h)
    assert tr.alpha == pytest.approx(0.0501, rel=0.03)
    assert tr.elevator == pytest.approx(-0.125, rel=0.03)


@pytest.mark.parametrize("speed", [12.0, 13.5, 15.0, 18.0])
def test_mh850_trims_from_12_to_18_mps(speed):
    tr = trim(load_airframe("mh850"), airspeed=speed, altitude=100.0)
    assert 0.0 < tr.throttle <= 1.0 and tr.residual < 1e-10


def test_turn_trim_banks_for_the_radius():
    tr = trim(load_airframe("mh850"), airspeed=13.5, altitude=100.0, turn_radius=60.0)
    expected = math.atan(13.5**2 / (constants.g * 60.0))
    assert tr.phi == pytest.approx(expected, abs=math.radians(1.0))
    left = trim(load_airframe("mh850"), airspeed=13.5, altitude=100.0, turn_radius=-60.0)
    assert left.phi == pytest.approx(-tr.phi, abs=1e-6)


def test_no_trim_beyond_the_propeller():
    with pytest.raises(TrimError, match="throttle would be"):
        trim(load_airframe("mh850"), airspeed=30.0, altitude=100.0)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", "sim", *args], capture_output=True, text=True, timeout=120
    )


def test_trim_and_linearize_cli_json():
    r = _cli("trim", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert math.degrees(out["alpha_rad"]) == pytest.approx(5.18, abs=0.05)
    r = _cli("linearize", "--json", "--ts", "0.1", "--psi")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["lon"]["states"] == ["u", "alpha", "theta", "q", "h"]
    assert len(out["lat"]["Ad"]) == 5 and out["lat"]["states"][-1] == "psi"
    assert {"short_period", "phugoid", "roll", "spiral", "dutch_roll"} <= set(out["modes"])


def test_trim_cli_bad_input_exits_2_with_one_line():
    for args, needle in (
        (["trim", "--speed", "fast"], "fast"),
        (["trim", "--airframe", "nope"], "nope"),
        (["linearize", "--ts", "-1"], "-1"),
        (["trim", "--speed", "60"], "throttle"),
    ):
        r = _cli(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert needle in r.stderr and r.stderr.strip().count("\n") == 0 and r.stdout == ""
    assert _cli("trim", "--help").returncode == 0


def test_climb_trim_and_its_linear_model():
    from sim.linearize import linearize

    gamma = math.radians(3.0)
    lm = linearize(load_airframe("mh850"), airspeed=14.0, altitude=100.0, gamma=gamma, ts=0.1)
    tr = lm.trim
    assert tr.theta - tr.alpha == pytest.approx(gamma, abs=1e-9)
    level = trim(load_airframe("mh850"), airspeed=14.0, altitude=100.0)
    assert tr.throttle > level.throttle  # climbing takes power
    # the altitude row of the model carries the climb: h_dot = V sin(gamma) at trim, so d(h_dot)/d(theta) ~ V
    assert lm.lon.A[4, 2] == pytest.approx(14.0 * math.cos(gamma), rel=0.02)
