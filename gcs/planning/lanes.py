"""Survey lanes over a field: parallel, centred across the field, split at notches and holes.

Works in local ENU metres. A lane bearing b (degrees clockwise from north, QGC's convention) gives
the lane direction u = (sin b, cos b) in (east, north). The field is rotated so that lanes run along
+x; lane centres sit symmetrically about the middle of the field's extent across the lanes, and there
are just enough of them for the footprints (width ``swath_m``, spacing ``spacing_m``) to reach both
edges, so no strip is left uncovered at either side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from gcs.planning.errors import PlanningError

#: lane pieces shorter than this (m) are not worth a turn
MIN_PIECE_M = 0.5
#: an extension covering less than this share of its strip cell is a sliver, not worth flying
SLIVER = 0.02


@dataclass(frozen=True)
class Lane:
    """One straight survey lane piece in ENU metres, oriented along +u (the planner may fly it backwards).

    strip: index of the lane line across the field (0 = lowest offset); several pieces can share a strip
    where the line crosses a notch or a hole.
    """

    strip: int
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length_m(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


def lane_region(field: Polygon | MultiPolygon, hole_clearance_m: float, direction: tuple[float, float]):
    """Where lanes may lie: the field with each hole swept +-clearance along the lane direction.

    A lane that ends at a hole needs that much room (run-out plus the turn's forward reach) before
    it; lanes passing beside a hole need none, so the sweep is along the lanes only.
    """
    parts = getattr(field, "geoms", [field])
    region = shapely.union_all([Polygon(p.exterior) for p in parts])
    ux, uy = direction[0] * hole_clearance_m, direction[1] * hole_clearance_m
    grown = []
    for ring in (r for p in parts for r in p.interiors):
        xy = np.asarray(ring.coords)
        # Minkowski sum of the hole with the segment [-c u, +c u]: the hole plus each edge swept
        quads = [
            shapely.MultiPoint(
                [
                    (a[0] - ux, a[1] - uy),
                    (b[0] - ux, b[1] - uy),
                    (a[0] + ux, a[1] + uy),
                    (b[0] + ux, b[1] + uy),
                ]
            ).convex_hull
            for a, b in zip(xy[:-1], xy[1:], strict=True)
        ]
        grown.append(shapely.union_all([Polygon(ring), *quads]))
    if grown:
        region = region.difference(shapely.union_all(grown))
    return region


def _intervals(geom) -> list[tuple[float, float]]:
    """x-ranges of the line parts of a clipped horizontal line, touching parts merged."""
    raw = []
    for g in getattr(geom, "geoms", [geom]):
        if isinstance(g, LineString) and not g.is_empty:
            xs = np.asarray(g.coords)[:, 0]
            raw.append((float(xs.min()), float(xs.max())))
        elif hasattr(g, "geoms"):
            raw += _intervals(g)
    merged: list[list[float]] = []
    for a, b in sorted(raw):
        if merged and a <= merged[-1][1] + 1e-6:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]


def _cover(pieces: list[list[float]], samples: list[tuple[float, float]], worth) -> list[list[float]]:
    """Grow the outer ends of a strip's centre-line pieces over the field's oblique edges.

    pieces: sorted [a, b] x-ranges of the centre line in the field; samples: x-ranges of the field on
    other lines of the strip and corners inside it. Only the first piece's start and the last piece's
    end grow: growing an inner end would run into a notch or towards a hole. ``worth(x0, x1)`` says
    whether the field inside the strip between x0 and x1 is more than a sliver. With no centre-line
    piece, the samples themselves make the pieces.
    """
    if not pieces:
        merged: list[list[float]] = []
        for a, b in sorted(samples):
            if merged and a <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        return merged
    first, last = pieces[0], pieces[-1]
    # a sample reaching the next piece spans the gap between them (a notch): it must not pull an end
    first_limit = pieces[1][0] if len(pieces) > 1 else math.inf
    last_limit = pieces[-2][1] if len(pieces) > 1 else -math.inf
    lo, hi = first[0], last[1]
    for a, b in samples:
        # growth below a millimetre (the clipping's rounding) needs no sliver test
        if a < lo and b < first_limit and (a > lo - 1e-3 or worth(a, first[0])):
            lo = a
        if b > hi and a > last_limit and (b < hi + 1e-3 or worth(last[1], b)):
            hi = b
    first[0], last[1] = lo, hi
    return pieces


def lanes_at(
    field: Polygon | MultiPolygon,
    bearing_deg: float,
    spacing_m: float,
    swath_m: float,
    hole_clearance_m: float,
) -> list[Lane]:
    """Lane pieces for one bearing (see the module docstring), strips in order of offset."""
    theta = math.pi / 2.0 - math.radians(bearing_deg)
    region = lane_region(field, hole_clearance_m, (math.cos(theta), math.sin(theta)))
    rot = affinity.rotate(region, -theta, origin=(0.0, 0.0), use_radians=True)
    full = affinity.rotate(field, -theta, origin=(0.0, 0.0), use_radians=True)
    minx, miny, maxx, maxy = full.bounds
    width = maxy - miny
    count = 1 if width <= swath_m else math.ceil((width - swath_m) / spacing_m - 1e-9) + 1
    mid = 0.5 * (miny + maxy)
    centres = mid + (np.arange(count) - (count - 1) / 2.0) * spacing_m
    # the centre line decides the pieces; lines across the strip extend them over oblique field ends
    # (just inside the strip edges, so a field edge lying on a strip edge does not count as field)
    fractions = (0.0, -0.499, -0.25, 0.25, 0.499)
    ys = (centres[:, None] + np.asarray(fractions)[None, :] * spacing_m).ravel()
    lines = shapely.linestrings([[[minx - 1.0, y], [maxx + 1.0, y]] for y in ys])
    clipped = shapely.intersection(lines, rot).reshape(count, len(fractions))
    cos_t, sin_t = math.cos(theta), math.sin(theta)

    def enu(x, y):
        return (x * cos_t - y * sin_t, x * sin_t + y * cos_t)

    # vertices (corners) inside a strip may reach past every sample line
    verts = (
        np.vstack(
            [np.asarray(r.coords) for p in getattr(rot, "geoms", [rot]) for r in [p.exterior, *p.interiors]]
        )
        if not rot.is_empty
        else np.zeros((0, 2))
    )
    out = []
    for k, y in enumerate(centres):
        pieces = [list(iv) for iv in _intervals(clipped[k, 0])]
        near = verts[np.abs(verts[:, 1] - y) < 0.499 * spacing_m, 0]
        samples = [iv for g in clipped[k, 1:] for iv in _intervals(g)] + [(x, x) for x in near]

        def worth(x0, x1, y=y):
            cell = box(x0, y - spacing_m / 2.0, x1, y + spacing_m / 2.0)
            return rot.intersection(cell).area >= SLIVER * (x1 - x0) * spacing_m

        for piece in _cover(pieces, samples, worth):
            if piece[1] - piece[0] >= MIN_PIECE_M:
                out.append(Lane(k, enu(piece[0], y), enu(piece[1], y)))
    if not out:
        raise PlanningError("no lane fits in the field (is it smaller than the turn clearance around holes?)")
    return out


def swath(lane: Lane, swath_m: float) -> Polygon:
    """Ground strip (m, ENU) the sensor sees along a lane: the lane +- swath_m/2 across it."""
    dx, dy = lane.end[0] - lane.start[0], lane.end[1] - lane.start[1]
    length = math.hypot(dx, dy)
    rect = box(0.0, -swath_m / 2.0, length, swath_m / 2.0)
    rect = affinity.rotate(rect, math.atan2(dy, dx), origin=(0.0, 0.0), use_radians=True)
    return affinity.translate(rect, lane.start[0], lane.start[1])


def coverage_fraction(field: Polygon | MultiPolygon, lanes: list[Lane], swath_m: float) -> float:
    """Share of the field's area (holes excluded) inside the union of the lanes' swaths."""
    covered = shapely.union_all([swath(lane, swath_m) for lane in lanes]).intersection(field)
    return float(covered.area / field.area)
