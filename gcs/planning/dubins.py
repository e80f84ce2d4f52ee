"""Dubins shortest paths for a fixed-wing aircraft turning at a constant radius.

A state is (east_m, north_m, heading_rad) in a local ENU plane, heading counter-clockwise from east
(the maths convention; a compass bearing b converts as heading = pi/2 - b). A path is three segments,
each an arc of radius R turning left (``"L"``) or right (``"R"``) or a straight (``"S"``), built from
the tangent circles of the two states. :func:`lengths` evaluates all pairs of many states at once
(numpy) for ordering lanes; :func:`shortest` returns one path to sample for waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
#: angles this close to a full turn are a numerical zero, not a loop
_ANGLE_EPS = 1e-9


def _mod2pi(a: np.ndarray) -> np.ndarray:
    a = np.mod(a, TWO_PI)
    return np.where(a > TWO_PI - _ANGLE_EPS, 0.0, a)


def _circle(x, y, h, r, side):
    """Centre of the turning circle on ``side`` (+1 left, -1 right) of a state."""
    return x - side * r * np.sin(h), y + side * r * np.cos(h)


def _words(q0, q1, r):
    """Segment angles/lengths of every Dubins word, vectorised over broadcastable state arrays.

    Returns {word: (a1, s_or_a2, a3, total_length)}; arcs are angles (rad), straights metres;
    infeasible words have length inf.
    """
    x0, y0, h0 = q0
    x1, y1, h1 = q1
    out = {}
    for word, s0, s1 in (("LSL", 1, 1), ("RSR", -1, -1), ("LSR", 1, -1), ("RSL", -1, 1)):
        cx0, cy0 = _circle(x0, y0, h0, r, s0)
        cx1, cy1 = _circle(x1, y1, h1, r, s1)
        vx, vy = cx1 - cx0, cy1 - cy0
        dist = np.hypot(vx, vy)
        phi = np.arctan2(vy, vx)
        if s0 == s1:
            theta = phi
            straight = dist
            ok = np.ones_like(dist, dtype=bool)
        else:
            ok = dist >= 2.0 * r
            ratio = np.clip(2.0 * r / np.where(dist > 0, dist, 1.0), -1.0, 1.0)
            # tangent point angle on the first circle, then the straight's heading
            gamma = phi - s0 * np.arccos(ratio)
            theta = gamma + s0 * np.pi / 2.0
            straight = np.sqrt(np.maximum(dist**2 - 4.0 * r * r, 0.0))
        a1 = _mod2pi(s0 * (theta - h0))
        a3 = _mod2pi(s1 * (h1 - theta))
        total = np.where(ok, r * (a1 + a3) + straight, np.inf)
        out[word] = (a1, straight, a3, total)
    for word, s0 in (("RLR", -1), ("LRL", 1)):
        cx0, cy0 = _circle(x0, y0, h0, r, s0)
        cx2, cy2 = _circle(x1, y1, h1, r, s0)
        vx, vy = cx2 - cx0, cy2 - cy0
        dist = np.hypot(vx, vy)
        ok = dist <= 4.0 * r
        phi = np.arctan2(vy, vx)
        xi = np.arccos(np.clip(dist / (4.0 * r), -1.0, 1.0))
        best = None
        for branch in (1.0, -1.0):
            cx1 = cx0 + 2.0 * r * np.cos(phi + branch * xi)
            cy1 = cy0 + 2.0 * r * np.sin(phi + branch * xi)
            gamma = np.arctan2(cy1 - cy0, cx1 - cx0)
            eta = np.arctan2(cy2 - cy1, cx2 - cx1)
            a1 = _mod2pi(s0 * (gamma + s0 * np.pi / 2.0 - h0))
            a2 = _mod2pi(s0 * (gamma - eta) + np.pi)
            a3 = _mod2pi(s0 * (h1 - eta + s0 * np.pi / 2.0))
            total = np.where(ok, r * (a1 + a2 + a3), np.inf)
            cand = (a1, a2, a3, total)
            if best is None:
                best = cand
            else:
                pick = cand[3] < best[3]
                best = tuple(np.where(pick, c, b) for c, b in zip(cand, best, strict=True))
        out[word] = best
    return out


def lengths(q0: np.ndarray, q1: np.ndarray, radius_m: float) -> np.ndarray:
    """Shortest Dubins path length (m) from states ``q0[..., 3]`` to ``q1[..., 3]`` (broadcast)."""
    return lengths_and_reversals(q0, q1, radius_m)[0]


#: an arc shorter than this (rad) does not count as a turn the other way
_REVERSAL_MIN_ANGLE_RAD = 1e-6


def lengths_and_reversals(q0: np.ndarray, q1: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Shortest Dubins path length (m) from states ``q0[..., 3]`` to ``q1[..., 3]`` (broadcast), and
    how many times that path reverses its turn (0, 1 or 2: an LSR or RSL word with both arcs, or
    an LRL or RLR one with its outer arcs; each a roll from one bank to the other)."""
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    words = _words((q0[..., 0], q0[..., 1], q0[..., 2]), (q1[..., 0], q1[..., 1], q1[..., 2]), radius_m)
    names = list(words)
    totals = np.stack([words[w][3] for w in names])
    best = np.argmin(totals, axis=0)
    reversals = np.zeros(best.shape, dtype=int)
    for k, word in enumerate(names):
        a1, mid, a3, _ = (np.broadcast_to(v, best.shape) for v in words[word])
        first, last = a1 > _REVERSAL_MIN_ANGLE_RAD, a3 > _REVERSAL_MIN_ANGLE_RAD
        if word in ("LSR", "RSL"):
            count = (first & last).astype(int)
        elif word in ("LRL", "RLR"):
            count = first.astype(int) + last.astype(int)
        else:
            continue
        reversals = np.where(best == k, count, reversals)
    return np.min(totals, axis=0), reversals


@dataclass(frozen=True)
class DubinsPath:
    """One shortest path: start state, radius (m), word like ``"LSR"`` and its three segment lengths (m)."""

    start: tuple[float, float, float]
    radius_m: float
    word: str
    segments: tuple[float, float, float]

    @property
    def length_m(self) -> float:
        return float(sum(self.segments))

    def pieces(self):
        """Yield (kind, start_state, length_m) per non-empty segment, kind in 'L', 'R', 'S'."""
        state = self.start
        for kind, length in zip(self.word, self.segments, strict=True):
            if length > 1e-9:
                yield kind, state, length
            state = advance(state, kind, length, self.radius_m)

    def sample(self, step_m: float) -> np.ndarray:
        """Points (N, 3) every <= step_m along the path, start and end included."""
        out = [np.asarray(self.start, dtype=float)[None, :]]
        for kind, state, length in self.pieces():
            n = max(1, int(np.ceil(length / step_m)))
            ds = np.linspace(length / n, length, n)
            out.append(np.array([advance(state, kind, d, self.radius_m) for d in ds]))
        return np.vstack(out)

    def waypoints(self, max_turn_rad: float) -> list[tuple[float, float, float]]:
        """States at each segment end and every <= max_turn_rad of heading along arcs (start excluded)."""
        out = []
        for kind, state, length in self.pieces():
            if kind == "S":
                out.append(advance(state, kind, length, self.radius_m))
                continue
            n = max(1, int(np.ceil(length / self.radius_m / max_turn_rad - 1e-9)))
            out += [advance(state, kind, length * k / n, self.radius_m) for k in range(1, n + 1)]
        return out


def advance(state, kind: str, length_m: float, radius_m: float) -> tuple[float, float, float]:
    """State after flying ``length_m`` of a segment of ``kind`` from ``state``."""
    x, y, h = state
    if kind == "S":
        return (x + length_m * np.cos(h), y + length_m * np.sin(h), h)
    side = 1.0 if kind == "L" else -1.0
    cx, cy = _circle(x, y, h, radius_m, side)
    h1 = h + side * length_m / radius_m
    return (
        float(cx + side * radius_m * np.sin(h1)),
        float(cy - side * radius_m * np.cos(h1)),
        float(np.mod(h1, TWO_PI)),
    )


def shortest(q0, q1, radius_m: float) -> DubinsPath:
    """The shortest Dubins path from state q0 to q1 (each (east_m, north_m, heading_rad))."""
    return shortest_many(np.asarray(q0, float)[None, :], np.asarray(q1, float)[None, :], radius_m)[0]


def shortest_many(q0: np.ndarray, q1: np.ndarray, radius_m: float) -> list[DubinsPath]:
    """Shortest paths between matching rows of two (N, 3) state arrays (one vectorised solve)."""
    words = _words((q0[:, 0], q0[:, 1], q0[:, 2]), (q1[:, 0], q1[:, 1], q1[:, 2]), radius_m)
    names = list(words)
    totals = np.stack([words[w][3] for w in names])
    best = np.argmin(totals, axis=0)
    out = []
    for i, w in enumerate(best):
        word = names[w]
        a1, mid, a3, _ = (float(np.asarray(v)[i]) for v in words[word])
        seg_mid = mid if word[1] == "S" else mid * radius_m
        out.append(
            DubinsPath(
                start=(float(q0[i, 0]), float(q0[i, 1]), float(q0[i, 2])),
                radius_m=radius_m,
                word=word,
                segments=(a1 * radius_m, seg_mid, a3 * radius_m),
            )
        )
    return out
