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


@pytest.mark.parametrize("kw, word", [({"kind": "mpc"}, "'mpc'"), ({"variant": "x"}, "'x'"),
                                      ({"backend": "qpoases"}, "'qpoases'"), ({"weights": "w"}, "'w'"),
                                      ({"kind": "pid", "gains": {"kp_foo": 1}}, "'kp_foo'")])
def test_factory_names_bad_value(kw, word):
    with pytest.raises(ValueError, match=word):
        make_controller(**kw)
