"""Elevon mixing: inverse pair, per-surface clipping, and the factory's bad-input errors."""

import math

import pytest

from autopilot.control.factory import make_controller
from autopilot.control.mixing import SURFACE_LIMIT_RAD, mix, unmix


def test_mix_unmix_roundtrip():
    for de, da in [(0.1, 0.05), (-0.2, 0.1), (0.0, -0.15)]:
        r, left = mix(de, da)
        assert unmix(r, left) == pytest.approx((de, da))


def test_each_surface_clipped_to_25_deg():
    r, left = mix(math.radians(-20), math.radians(10))
    assert r == pytest.approx(math.radians(-10))
    assert left == -SURFACE_LIMIT_RAD


def test_positive_aileron_is_right_trailing_edge_down():
    r, left = mix(0.0, 0.1)
    assert r > 0 > left


@pytest.mark.parametrize(
    "kw, word",
    [
        ({"kind": "mpc"}, "'mpc'"),
        ({"variant": "x"}, "'x'"),
        ({"backend": "qpoases"}, "'qpoases'"),
        ({"weights": "w"}, "'w'"),
        ({"kind": "pid", "gains": {"kp_foo": 1}}, "'kp_foo'"),
    ],
)
def test_factory_names_bad_value(kw, word):
    with pytest.raises(ValueError, match=word):
        make_controller(**kw)


@pytest.mark.parametrize("kind", ["pid", "lqr", "trmpc"])
def test_non_finite_input_holds_last_command_and_is_counted(kind):
    from autopilot.control.api import Setpoint, VehicleState

    c = make_controller(kind)
    t = c.artifact.trim
    good = VehicleState(
        0.0, 0, 0, 100, (13.5, 0, 0), 0, t.theta_rad, 0, 0, 0, 0, 13.5, t.u_mps, 0, t.w_mps, t.alpha_rad, 0, 0
    )
    first = c.step(good, Setpoint(13.5, 100, 0.0))
    assert all(type(v) is float for v in (first.elevon_right_rad, first.elevon_left_rad, first.throttle))
    bad = VehicleState(
        0.05,
        0,
        0,
        math.nan,
        (13.5, 0, 0),
        0,
        t.theta_rad,
        0,
        0,
        0,
        0,
        13.5,
        t.u_mps,
        0,
        t.w_mps,
        t.alpha_rad,
        0,
        0,
    )
    assert c.step(bad, Setpoint(13.5, 100, 0.0)) == first
    assert c.step(good, Setpoint(math.inf, 100, 0.0)) == first
    assert c.bad_inputs == 2
