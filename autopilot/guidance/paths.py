"""The paths guidance follows, and their geometry.

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Line:
    """Follow the straight line from ``a`` to ``b`` (and beyond b); ``ahead``: the waypoints that
    follow b, so turns can be anticipated."""

    a: tuple[float, float]
    b: tuple[float, float]
    ahead: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True, slots=True)
class Orbit:
    """Circle ``center`` at ``radius`` (m); ``ccw`` counter-clockwise seen from above."""

    center: tuple[float, float]
    radius: float
    ccw: bool = False


def wrap_pi(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def cross_track(
    a: tuple[float, float], b: tuple[float, float], p: tuple[float, float]
) -> tuple[float, float]:
    """Signed cross-track error (m, + right of a->b) and along-track distance from a (m); for a
    zero-length leg (a == b) the distance of ``p`` from the point and 0.

    The cross-product form of the paper's eq. (cte): it is defined for legs in any direction,
    east-west ones included, where the paper's division by N_{n+1} - N_n is not.
    """
    dn, de = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dn, de)
    pn, pe = p[0] - a[0], p[1] - a[1]
    if length < 1e-9:
        return math.hypot(pn, pe), 0.0
    return (dn * pe - de * pn) / length, (dn * pn + de * pe) / length


@functools.lru_cache(maxsize=64)
def _segments(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Courses (rad) and lengths (m) of a polyline's non-degenerate segments (cached: a leg's
    polyline is the same for every guidance step along it)."""
    courses, lengths = [], []
    for (n0, e0), (n1, e1) in zip(points[:-1], points[1:], strict=True):
        length = math.hypot(n1 - n0, e1 - e0)
        if length > 1e-6:
            courses.append(math.atan2(e1 - e0, n1 - n0))
            lengths.append(length)
    return tuple(courses), tuple(lengths)


def path_profile(points: tuple[tuple[float, float], ...], s: float) -> tuple[float, float]:
    """Course (rad) and curvature (1/m, + turning right) at arc length ``s`` along a polyline.

    The polyline stands for a smooth path: each vertex's turn is spread over the half-segments on
    either side of it, with constant curvature there (for a circle sampled at equal chords this is
    exactly 1/R), and the course turns linearly across that stretch. Before the first point or past
    the last, the end segment's course with zero curvature.
    """
    courses, lengths = _segments(points)
    if not courses:
        return 0.0, 0.0
    start = 0.0  # arc length at the start of segment i
    for i in range(len(courses)):
        end = start + lengths[i]
        if i + 1 < len(courses):
            turn = wrap_pi(courses[i + 1] - courses[i])
            lo, hi = end - lengths[i] / 2.0, end + lengths[i + 1] / 2.0
            if lo <= s < hi:
                f = (s - lo) / (hi - lo)
                return wrap_pi(courses[i] + f * turn), turn / (hi - lo)
        if s < end or i + 1 == len(courses):
            return courses[i], 0.0
        start = end
    return courses[-1], 0.0
