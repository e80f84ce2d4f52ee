"""Survey lanes over a field: parallel, centred across the field, split at notches and no-fly zones.

Works in local ENU metres. A lane bearing b (degrees clockwise from north, QGC's convention) gives
the lane direction u = (sin b, cos b) in (east, north). The field is rotated so that lanes run along
+x; lane centres sit symmetrically about the middle of the field's extent across the lanes, and there
are just enough of them for the footprints (width ``swath_m``, spacing ``spacing_m``) to reach both
edges, so no strip is left uncovered at either side. Holes in the field (ground without crop) are
overflown: lanes run straight across them. No-fly zones split lanes, which stop a run-out plus a turn
short of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from gcs.planning.errors import PlanningError

#: lane pieces shorter than this (m) are not worth a turn
MIN_PIECE_M = 0.5
#: parts of the field inside a strip smaller than this (m2) are not worth a lane
MIN_PART_M2 = 1.0
#: how much narrower than the lane spacing a strip is cut (m), see lanes_at
STRIP_MARGIN_M = 0.25


@dataclass(frozen=True)
class Lane:
    """One straight survey lane piece in ENU metres, oriented along +u (the planner may fly it backwards).

    strip: index of the lane line across the field (0 = lowest offset); several pieces can share a strip
    where the line crosses a notch or a no-fly zone.
    """

    strip: int
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length_m(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


def outline(field: Polygon | MultiPolygon):
    """The field with its holes filled: lanes run straight over ground without crop."""
    return shapely.union_all([Polygon(p.exterior) for p in getattr(field, "geoms", [field])])


def swept(obstacles, clearance_m: float, direction: tuple[float, float]):
    """Obstacles swept +-clearance along the lane direction (their Minkowski sum with that segment).

    A lane that ends at an obstacle needs that much room (run-out plus the turn's forward reach)
    before it; lanes passing beside one need none, so the sweep is along the lanes only.
    """
    ux, uy = direction[0] * clearance_m, direction[1] * clearance_m
    grown = []
    for poly in getattr(obstacles, "geoms", [obstacles]):
        quads = [
            shapely.MultiPoint(
                [
                    (a[0] - ux, a[1] - uy),
                    (b[0] - ux, b[1] - uy),
                    (a[0] + ux, a[1] + uy),
                    (b[0] + ux, b[1] + uy),
                ]
            ).convex_hull
            for ring in (poly.exterior, *poly.interiors)
            for a, b in zip(np.asarray(ring.coords)[:-1], np.asarray(ring.coords)[1:], strict=True)
        ]
        grown.append(shapely.union_all([poly, *quads]))
    return shapely.union_all(grown)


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


def _strip_pieces(component, centre: list[tuple[float, float]], others: list[tuple[float, float]]):
    """Lane pieces (x-ranges) for one connected part of the field inside a strip.

    centre: the centre line's x-ranges inside this part; others: its x-ranges in other parts. The
    outer ends grow to the part's extent, so the swath covers its oblique edges and corners, unless
    that would run over another stretch of the centre line (then the lane would bridge a gap outside
    the field); inner ends stay where the centre line leaves the field, so a lane never bridges a
    notch. A part the centre line misses gets one lane over it.
    """
    minx, _, maxx, _ = component.bounds
    if not centre:
        return [[minx, maxx]]
    pieces = [list(iv) for iv in centre]
    if not any(minx <= b and a < pieces[0][0] for a, b in others):
        pieces[0][0] = min(pieces[0][0], minx)
    if not any(a <= maxx and b > pieces[-1][1] for a, b in others):
        pieces[-1][1] = max(pieces[-1][1], maxx)
    return pieces


def _fill_pieces(part, centre: list[tuple[float, float]], spacing_m: float):
    """Short lanes for field a strip keeps between two of its lane pieces (the band below a notch's floor).

    The strip's own lanes stop at the notch, so the band of field between the strip edge and the
    notch floor would stay uncovered. A lane along the middle of that band, clipped to the field,
    covers it without entering the notch; bands under a quarter of a lane's square are left.
    Returns (x0, x1, y) of each.
    """
    out = []
    _, y0, _, y1 = part.bounds
    for (_, b), (a, _) in zip(centre[:-1], centre[1:], strict=True):
        gap = part.intersection(box(b, y0 - 1.0, a, y1 + 1.0))
        # an opening drops hair-thin slivers along the notch's sides, which would skew the band's extent
        gap = gap.buffer(-STRIP_MARGIN_M, join_style="mitre").buffer(STRIP_MARGIN_M, join_style="mitre")
        for g in getattr(gap, "geoms", [gap]):
            if not isinstance(g, Polygon) or g.area < 0.25 * spacing_m**2:
                continue
            gx0, gy0, gx1, gy1 = g.bounds
            y = 0.5 * (gy0 + gy1)
            line = LineString([(gx0 - 1.0, y), (gx1 + 1.0, y)]).intersection(g)
            out += [(lo, hi, y) for lo, hi in _intervals(line)]
    return out


def lanes_at(
    field: Polygon | MultiPolygon,
    bearing_deg: float,
    spacing_m: float,
    swath_m: float,
    no_fly=None,
    clearance_m: float = 0.0,
) -> list[Lane]:
    """Lane pieces for one bearing (see the module docstring), strips in order of offset.

    field: ENU (Multi)Polygon; its holes are filled (lanes fly over them).
    no_fly: ENU (Multi)Polygon the lanes must stay out of, and ``clearance_m`` short of it along them.
    """
    theta = math.pi / 2.0 - math.radians(bearing_deg)
    region = outline(field)
    full = affinity.rotate(region, -theta, origin=(0.0, 0.0), use_radians=True)
    blocked = None
    if no_fly is not None:
        zone = swept(no_fly, clearance_m, (math.cos(theta), math.sin(theta)))
        region = region.difference(zone)
        blocked = affinity.rotate(zone, -theta, origin=(0.0, 0.0), use_radians=True)
    rot = affinity.rotate(region, -theta, origin=(0.0, 0.0), use_radians=True)
    minx, miny, maxx, maxy = full.bounds
    width = maxy - miny
    count = 1 if width <= swath_m else math.ceil((width - swath_m) / spacing_m - 1e-9) + 1
    mid = 0.5 * (miny + maxy)
    centres = mid + (np.arange(count) - (count - 1) / 2.0) * spacing_m
    lines = shapely.linestrings([[[minx - 1.0, y], [maxx + 1.0, y]] for y in centres])
    # strips a little narrower than the spacing, so that a field edge running along a strip edge
    # (or a hair across it) does not count as field; the swath is at least the spacing wide anyway
    half = spacing_m / 2.0 - min(STRIP_MARGIN_M, 0.01 * spacing_m)
    strips = shapely.box(minx - 1.0, centres - half, maxx + 1.0, centres + half)
    clipped_lines = shapely.intersection(lines, rot)
    clipped_strips = shapely.intersection(strips, rot)
    cos_t, sin_t = math.cos(theta), math.sin(theta)

    def enu(x, y):
        return (x * cos_t - y * sin_t, x * sin_t + y * cos_t)

    out = []
    for k, y in enumerate(centres):
        parts = [
            g
            for g in getattr(clipped_strips[k], "geoms", [clipped_strips[k]])
            if isinstance(g, Polygon) and g.area > MIN_PART_M2
        ]
        centre = _intervals(clipped_lines[k])
        pieces = []
        for part in parts:
            inside = [iv for iv in centre if part.intersects(Point(0.5 * (iv[0] + iv[1]), y))]
            others = [iv for iv in centre if iv not in inside]
            pieces += [(a, b, y) for a, b in _strip_pieces(part, inside, others)]
            pieces += _fill_pieces(part, inside, spacing_m)
        if blocked is not None:
            # a piece grown to its strip's extent can reach past a zone that blocks only part of the strip
            pieces = [
                (a, b, yy)
                for x0, x1, yy in pieces
                for a, b in _intervals(LineString([(x0, yy), (x1, yy)]).difference(blocked))
            ]
        for a, b, yy in sorted(pieces):
            if b - a >= MIN_PIECE_M:
                out.append(Lane(k, enu(a, yy), enu(b, yy)))
    if not out:
        raise PlanningError(
            "no lane fits in the field (is it smaller than the turn clearance around no-fly zones?)"
        )
    return out


def extended(lane: Lane, margin_m: float) -> Lane:
    """The lane lengthened by ``margin_m`` (m) at both ends, along its own direction."""
    if margin_m <= 0.0:
        return lane
    dx, dy = lane.end[0] - lane.start[0], lane.end[1] - lane.start[1]
    length = max(math.hypot(dx, dy), 1e-12)
    ux, uy = dx / length * margin_m, dy / length * margin_m
    return Lane(lane.strip, (lane.start[0] - ux, lane.start[1] - uy), (lane.end[0] + ux, lane.end[1] + uy))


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
