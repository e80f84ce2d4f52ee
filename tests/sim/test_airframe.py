"""Airframe files: the bundled sets load; bad files are refused with the field and the file named."""

from __future__ import annotations

import math

import pytest

from sim.airframe import AIRFRAME_DIR, AirframeError, available_airframes, load_airframe

#: the lateral derivatives the surrogate's wingtip fins change (sim/airframes/README.md)
FIN_KEYS = ("c_y_beta", "c_y_r", "c_n_beta", "c_n_r")


def test_bundled_airframes_load_with_their_published_values():
    assert {"mh850", "zagi", "aerosonde"} <= set(available_airframes())
    mh = load_airframe("mh850")
    assert mh.mass_kg == 1.0 and mh.span_m == 0.85
    assert mh.wing_area_m2 == pytest.approx(0.2491)
    # the surrogate keeps the Zagi's dimensionless derivatives, but for its fins' directional ones
    zagi = load_airframe("zagi")
    assert mh.longitudinal == zagi.longitudinal
    assert {k: v for k, v in mh.lateral.items() if k not in FIN_KEYS} == {
        k: v for k, v in zagi.lateral.items() if k not in FIN_KEYS
    }
    assert zagi.mass_kg == 1.56 and zagi.longitudinal["c_m_alpha"] == -0.5675
    aero = load_airframe("aerosonde")
    assert aero.mass_kg == 11.0 and aero.propulsion_model == "motor_prop"
    assert mh.surface_limit_rad == pytest.approx(math.radians(25.0))


def test_surrogate_fins_give_the_documented_increments():
    # the fin geometry stated in mh850.toml and sim/airframes/README.md: total area 0.05 S, arm
    # 0.25 m, lift slope 2.5 /rad, centroid in the wing plane
    mh, zagi = load_airframe("mh850"), load_airframe("zagi")
    a_sv, arm = 2.5 * 0.05, 0.25 / mh.span_m
    expected = {
        "c_y_beta": -a_sv,
        "c_y_r": 2 * a_sv * arm,
        "c_n_beta": a_sv * arm,
        "c_n_r": -2 * a_sv * arm**2,
    }
    for key, increment in expected.items():
        assert mh.lateral[key] - zagi.lateral[key] == pytest.approx(increment, abs=1e-5), key


def test_surrogate_is_documented_as_a_derivation():
    text = (AIRFRAME_DIR / "mh850.toml").read_text()
    assert "NOT published MH850 data" in text and "Zagi" in text and "fins" in text
    assert "not published MH850 data" in (AIRFRAME_DIR / "README.md").read_text()
    assert "not published" in load_airframe("mh850").description


def test_load_by_path_and_scaled_copy(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text((AIRFRAME_DIR / "mh850.toml").read_text())
    af = load_airframe(str(path))
    assert af.source == str(path)
    s = af.scaled(mass=1.1, inertia=0.9)
    assert s.mass_kg == pytest.approx(1.1) and s.jx_kgm2 == pytest.approx(0.9 * af.jx_kgm2)
    assert s.jxz_kgm2 == pytest.approx(0.9 * af.jxz_kgm2) and s.jy_kgm2 == pytest.approx(0.9 * af.jy_kgm2)
    assert af.mass_kg == 1.0  # the original is untouched


def _broken(tmp_path, old: str, new: str):
    text = (AIRFRAME_DIR / "mh850.toml").read_text()
    assert old in text
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(AirframeError) as err:
        load_airframe(str(path))
    msg = str(err.value)
    assert "broken.toml" in msg and "\n" not in msg
    return msg


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("mass_kg = 1.0", "", "mass.mass_kg"),  # missing
        ("mass_kg = 1.0", "mass_kg = -1.0", "mass.mass_kg"),  # out of range
        ("mass_kg = 1.0", 'mass_kg = "heavy"', "mass.mass_kg"),  # wrong type
        ("mass_kg = 1.0", "mass_g = 1000.0", "mass.mass_g"),  # wrong unit in the key
        ("oswald = 0.9", "oswald = 1.7", "geometry.oswald"),
        ('drag_model = "polar"', 'drag_model = "magic"', "longitudinal.drag_model"),
        ("surface_limit_deg = 25.0", "surface_limit_rad = 0.43", "actuators.surface_limit_rad"),
        ('model = "kmotor"', 'model = "rocket"', "propulsion.model"),
        ("k_motor_mps = 25.0", "", "propulsion.k_motor_mps"),
    ],
)
def test_bad_field_is_named(tmp_path, old, new, field):
    assert field in _broken(tmp_path, old, new)


def test_bad_toml_and_unknown_names(tmp_path):
    assert "not valid TOML" in _broken(tmp_path, "[mass]", "[mass")
    with pytest.raises(AirframeError, match="unknown airframe 'cessna'"):
        load_airframe("cessna")
