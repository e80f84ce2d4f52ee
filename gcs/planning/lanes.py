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


def lane_region(field: Polygon | MultiPolygon, hole_clearance_m: float) -> Polygon | MultiPolygon:
    """Where lanes may lie: the field with each hole grown by the clearance a turn needs before it."""
    parts = getattr(field, "geoms", [field])
    holes = [Polygon(r) for p in parts for r in p.interiors]
    region = shapely.union_all([Polygon(p.exterior) for p in parts])
    if holes:
        region = region.difference(shapely.union_all(holes).buffer(hole_clearance_m, join_style="mitre"))
    return region


def _intervals(geom) -> list[tuple[float, float]]:
    """x-ranges of the line parts of a clipped horizontal line."""
    out = []
    for g in getattr(geom, "geoms", [geom]):
        if isinstance(g, LineString) and not g.is_empty:
            xs = np.asarray(g.coords)[:, 0]
            out.append((float(xs.min()), float(xs.max())))
        elif hasattr(g, "geoms"):
            out += _intervals(g)
    return sorted(out)


def lanes_at(
    field: Polygon | MultiPolygon,
    bearing_deg: float,
    spacing_m: float,
    swath_m: float,
    hole_clearance_m: float,
) -> list[Lane]:
    """Lane pieces for one bearing (see the module docstring), strips in order of offset."""
    theta = math.pi / 2.0 - math.radians(bearing_deg)
    region = lane_region(field, hole_clearance_m)
    rot = affinity.rotate(region, -theta, origin=(0.0, 0.0), use_radians=True)
    full = affinity.rotate(field, -theta, origin=(0.0, 0.0), use_radians=True)
    minx, miny, maxx, maxy = full.bounds
    width = maxy - miny
    count = 1 if width <= swath_m else math.ceil((width - swath_m) / spacing_m - 1e-9) + 1
    mid = 0.5 * (miny + maxy)
    centres = mid + (np.arange(count) - (count - 1) / 2.0) * spacing_m
    # the centre line decides the pieces; lines across the strip extend them over oblique field ends
    fractions = (0.0, -0.5, -0.25, 0.25, 0.5)
    ys = (centres[:, None] + np.asarray(fractions)[None, :] * spacing_m).ravel()
    lines = shapely.linestrings([[[minx - 1.0, y], [maxx + 1.0, y]] for y in ys])
    clipped = shapely.intersection(lines, rot).reshape(count, len(fractions))
    cos_t, sin_t = math.cos(theta), math.sin(theta)

    def enu(x, y):
        return (x * cos_t - y * sin_t, x * sin_t + y * cos_t)

    out = []
    for k, y in enumerate(centres):
        pieces = [list(iv) for iv in _intervals(clipped[k, 0])]
        samples = [iv for g in clipped[k, 1:] for iv in _intervals(g)]
        for i, piece in enumerate(pieces):
            over = [iv for iv in samples if iv[1] >= piece[0] and iv[0] <= piece[1]]
            if not over:
                continue
            lo, hi = min(iv[0] for iv in over), max(iv[1] for iv in over)
            # extend only where that does not run into the neighbouring piece (a notch or a hole)
            if i == 0 or lo > pieces[i - 1][1]:
                piece[0] = min(piece[0], lo)
            if i == len(pieces) - 1 or hi < pieces[i + 1][0]:
                piece[1] = max(piece[1], hi)
        leftovers = sorted(iv for iv in samples if not any(iv[1] >= p[0] and iv[0] <= p[1] for p in pieces))
        extra: list[list[float]] = []
        for iv in leftovers:
            if extra and iv[0] <= extra[-1][1]:
                extra[-1][1] = max(extra[-1][1], iv[1])
            else:
                extra.append(list(iv))
        for a, b in sorted(pieces + extra):
            if b - a >= MIN_PIECE_M:
                out.append(Lane(k, enu(a, y), enu(b, y)))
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
