"""Path geometry: cross-track distance and along-track position on a leg."""

from __future__ import annotations

import math

import pytest

from autopilot.guidance.paths import cross_track


@pytest.mark.parametrize(
    "a,b", [((0, 0), (0, 100)), ((0, 0), (100, 0)), ((5, 5), (-95, 5)), ((0, 0), (0, -100))]
)
def test_cross_track_sign_and_east_west_legs(a, b):
    # a point 3 m to the right of the leg, 40 m along it
    chi = math.atan2(b[1] - a[1], b[0] - a[0])
    p = (a[0] + 40 * math.cos(chi) - 3 * math.sin(chi), a[1] + 40 * math.sin(chi) + 3 * math.cos(chi))
    xt, along = cross_track(a, b, p)
    assert xt == pytest.approx(3.0) and along == pytest.approx(40.0)


def test_cross_track_equals_paper_form_where_defined():
    a, b, p = (10.0, 2.0), (60.0, 30.0), (35.0, 10.0)
    (na, ea), (nb, eb), (n, e) = a, b, p
    # the paper's eq. (cte): distance of P from the line, by the slope of the leg (N_{n+1} != N_n)
    m = (eb - ea) / (nb - na)
    paper = abs(e - ea - m * (n - na)) / math.sqrt(1 + m * m)
    assert abs(cross_track(a, b, p)[0]) == pytest.approx(paper)
