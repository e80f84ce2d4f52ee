"""A waypoint polyline as a smooth (C1) path: straight pieces joined by fillet arcs.

At each interior vertex the two legs are joined by the circular arc tangent to both at the tangent
distance d = min(L_in, L_out) / 2 from the vertex (radius d / tan(|turn| / 2)); a turn arc the
planner sampled at equal chords becomes one arc through the chord midpoints. Course is continuous
along the path and curvature is piecewise constant, so a follower sees no jump in its references
when the navigator moves from one leg to the next (the polyline read leg by leg, with the curvature
of each vertex unknown before it, is what made the turns ring).

Positions are (north, east) metres in the home NED frame; courses in radians, north = 0, east = +pi/2;
curvature in 1/m, + turning right (clockwise seen from above).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from autopilot.guidance.paths import wrap_pi

#: a turn below this (rad) at a vertex is taken as straight (no fillet)
MIN_TURN_RAD = 1e-6
#: a point this close (m) to the straight between its neighbours is one the path runs straight through
STRAIGHT_THROUGH_M = 0.05


@dataclass(frozen=True, slots=True)
class Piece:
    """One piece of the smooth path, starting at arc length ``s0`` (m) with ``length`` (m).

    A straight (``curvature`` 0) starts at ``start`` with course ``course0``; an arc (curvature
    1 / radius, signed) additionally has its ``center``.
    """

    s0: float
    length: float
    start: tuple[float, float]
    course0: float
    curvature: float
    center: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class PathPoint:
    """The path where it is closest to the aircraft.

    s: arc length (m); point: position; course: path course (rad); curvature (1/m, + right);
    error: signed distance of the aircraft from it (m, + right of the path).
    """

    s: float
    point: tuple[float, float]
    course: float
    curvature: float
    error: float


def _dedupe(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    out = [points[0]]
    for q in points[1:]:
        if math.dist(q, out[-1]) > 1e-6:
            out.append(q)
    return tuple(out)


def _corners(points: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
    """The distinct points without those the path runs straight through (a lane's ends, where the
    camera switches): they lie on the straight either way, and counted as corners they would halve
    the fillet of the turn next to them."""
    pts = _dedupe(points)
    out = [pts[0]]
    for i in range(1, len(pts) - 1):
        p, q, r = out[-1], pts[i], pts[i + 1]
        dn, de = r[0] - p[0], r[1] - p[1]
        span = math.hypot(dn, de)
        ahead = (q[0] - p[0]) * dn + (q[1] - p[1]) * de
        # q lies on the segment p-r (within the rounding of a mission's 1e-7 deg coordinates)
        through = span > 0.0 and 0.0 < ahead < span * span
        if not through or abs(dn * (q[1] - p[1]) - de * (q[0] - p[0])) / span > STRAIGHT_THROUGH_M:
            out.append(q)
    out.append(pts[-1])
    return tuple(out)


@functools.lru_cache(maxsize=32)
def pieces(points: tuple[tuple[float, float], ...]) -> tuple[Piece, ...]:
    """The smooth path through ``points`` (at least two distinct ones), from the first point to the
    last (cached: a leg's polyline is the same at every guidance step along it)."""
    if len(_dedupe(points)) < 2:
        raise ValueError("a path needs two distinct points")
    pts = _corners(points)
    courses = [math.atan2(q[1] - p[1], q[0] - p[0]) for p, q in zip(pts[:-1], pts[1:], strict=True)]
    lengths = [math.dist(p, q) for p, q in zip(pts[:-1], pts[1:], strict=True)]
    # tangent distance used at each vertex (0 at the ends)
    cut = [0.0] * len(pts)
    for i in range(1, len(pts) - 1):
        if abs(wrap_pi(courses[i] - courses[i - 1])) > MIN_TURN_RAD:
            cut[i] = 0.5 * min(lengths[i - 1], lengths[i])
    out: list[Piece] = []
    s = 0.0
    for i, (course, length) in enumerate(zip(courses, lengths, strict=True)):
        a = pts[i]
        straight = length - cut[i] - cut[i + 1]
        start = (a[0] + cut[i] * math.cos(course), a[1] + cut[i] * math.sin(course))
        if straight > 1e-9:
            out.append(Piece(s, straight, start, course, 0.0))
            s += straight
        if cut[i + 1] > 0.0:
            turn = wrap_pi(courses[i + 1] - course)
            radius = cut[i + 1] / math.tan(abs(turn) / 2.0)
            side = 1.0 if turn > 0 else -1.0  # + right turn: the centre is on the right
            b = pts[i + 1]
            t0 = (b[0] - cut[i + 1] * math.cos(course), b[1] - cut[i + 1] * math.sin(course))
            center = (t0[0] - side * radius * math.sin(course), t0[1] + side * radius * math.cos(course))
            arc = radius * abs(turn)
            out.append(Piece(s, arc, t0, course, side / radius, center))
            s += arc
    return tuple(out)


def piece_at(piece: Piece, ds: float) -> tuple[tuple[float, float], float]:
    """Position and course ``ds`` metres into ``piece`` (beyond its ends: extended)."""
    course = piece.course0 + piece.curvature * ds
    if piece.center is None:
        return (piece.start[0] + ds * math.cos(course), piece.start[1] + ds * math.sin(course)), course
    r = 1.0 / piece.curvature  # signed
    c = piece.center
    return (c[0] + r * math.sin(course), c[1] - r * math.cos(course)), course


def _project(piece: Piece, p: tuple[float, float], open_start: bool, open_end: bool) -> tuple[float, float]:
    """(ds, distance): the point of ``piece`` closest to ``p`` (ds from its start, clamped to the
    piece except at an open end) and the distance to it."""
    if piece.center is None:
        dn, de = p[0] - piece.start[0], p[1] - piece.start[1]
        ds = dn * math.cos(piece.course0) + de * math.sin(piece.course0)
    else:
        un, ue = p[0] - piece.center[0], p[1] - piece.center[1]
        # the course of the circle's point on the ray from the centre through p
        course = math.atan2(un, -ue) if piece.curvature > 0 else math.atan2(-un, ue)
        half_sweep = 0.5 * piece.curvature * piece.length
        # wrapped about the arc's middle, so the cut lies opposite the arc
        ds = (wrap_pi(course - piece.course0 - half_sweep) + half_sweep) / piece.curvature
    lo = -math.inf if open_start else 0.0
    hi = math.inf if open_end else piece.length
    ds = min(max(ds, lo), hi)
    q, _ = piece_at(piece, ds)
    return ds, math.dist(p, q)


def closest(
    points: tuple[tuple[float, float], ...], p: tuple[float, float], near_s: tuple[float, float]
) -> PathPoint:
    """The point of the smooth path through ``points`` closest to ``p`` among the pieces that overlap
    the arc-length window ``near_s`` (m; the rest of the path, which may come back near the aircraft
    in a tight pattern, is not considered). The path's first and last straight extend beyond its
    ends."""
    ps = pieces(points)
    best: tuple[float, int, float] | None = None
    for i, piece in enumerate(ps):
        if piece.s0 + piece.length < near_s[0] - 1e-9 and i + 1 < len(ps):
            continue
        if piece.s0 > near_s[1] + 1e-9 and best is not None:
            break
        ds, dist = _project(piece, p, i == 0, i + 1 == len(ps))
        if best is None or dist < best[0] - 1e-9:
            best = (dist, i, ds)
    assert best is not None
    _, i, ds = best
    piece = ps[i]
    q, course = piece_at(piece, ds)
    error = -(p[0] - q[0]) * math.sin(course) + (p[1] - q[1]) * math.cos(course)
    return PathPoint(piece.s0 + ds, q, wrap_pi(course), piece.curvature, error)


def course_at(points: tuple[tuple[float, float], ...], s: float) -> float:
    """Path course (rad) at arc length ``s`` (m); before the start or past the end, the end course."""
    ps = pieces(points)
    for piece in ps:
        if s < piece.s0 + piece.length:
            return wrap_pi(piece_at(piece, max(s - piece.s0, 0.0))[1])
    last = ps[-1]
    return wrap_pi(piece_at(last, last.length)[1])


@functools.lru_cache(maxsize=64)
def vertex_s(points: tuple[tuple[float, float], ...], index: int) -> float:
    """Arc length (m) at which the path passes ``points[index]``: the vertex projected onto the path
    up to the leg after it, the middle of its fillet (cached per leg). Only that stretch is searched
    because a pattern flown again (a second lap) lies on the same lines, and the vertex projected onto
    the whole path could land on a later lap."""
    stretch = points[: index + 2]
    if len(_dedupe(stretch)) < 2:
        return 0.0
    return closest(stretch, points[index], (-math.inf, math.inf)).s
