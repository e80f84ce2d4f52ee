"""Image quality of a flown survey (pure): coverage by the flown footprints with the gaps as polygons,
the GSD achieved and the overlaps achieved along and across track.

All geometry is in the photos' local frame (east/north metres from home, :mod:`gcs.report.photos`).

- Coverage: area of the field inside the union of the footprints / field area (seen at least once,
  exact polygon geometry with shapely, no raster); the gaps are field minus that union, so the gap
  area is the field area minus the covered area.
- GSD (cm/px) per photo: H * sensor width / (focal length * image width) at the photo's height H
  above ground (square pixels, as QGC computes it); only with an imaging camera.
- Lanes: runs of consecutive photos whose heading changes by less than :data:`MAX_RUN_TURN_DEG` and
  whose spacing is under :data:`MAX_RUN_GAP` times the median spacing of the flight.
- Front overlap per consecutive pair in a lane: 1 - d / F, d the distance between the two photo
  centres along the lane, F the footprint length along track at their mean height. Side overlap per
  photo: 1 - s / S, s its distance to the nearest other parallel lane's line that spans it, S the
  footprint width across track at its height. Both in percent, per lane (min, median) and overall.
- Flags: front below :data:`FRONT_OVERLAP_MIN_PCT` or side below :data:`SIDE_OVERLAP_MIN_PCT` (the
  usual minimums for photogrammetry), and photos banked or pitched beyond :data:`MAX_TILT_DEG`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymap3d
from shapely import difference, intersection, set_precision, unary_union
from shapely.geometry import Polygon, mapping
from shapely.geometry.polygon import orient

from gcs.planning.camera import Camera
from gcs.report.coverage import FieldOfView
from gcs.report.geometry import to_en
from gcs.report.photos import Photo, nominal_footprint_m

MAX_RUN_TURN_DEG = 30.0
MAX_RUN_GAP = 3.0
FRONT_OVERLAP_MIN_PCT = 70.0
SIDE_OVERLAP_MIN_PCT = 60.0
MAX_TILT_DEG = 10.0
#: precision grid of the coverage overlay (m)
GRID_M = 1e-3
#: parallel lanes: headings within this angle (either direction)
PARALLEL_DEG = 20.0


@dataclass
class Quality:
    """The figures (``summary``, JSON-ready), and the field and the gaps as polygons (east/north m)."""

    summary: dict
    field_en: Polygon | None
    gaps_en: list[Polygon] = field(default_factory=list)


def _r(x, digits: int = 3):
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def _spread(values) -> dict | None:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not len(v):
        return None
    return {"min": _r(v.min()), "median": _r(float(np.median(v))), "max": _r(v.max())}


def lanes_of(photos: list[Photo]) -> list[list[int]]:
    """Runs of consecutive photos taken on one straight lane (see the module docstring)."""
    if not photos:
        return []
    xy = np.array([[p.east_m, p.north_m] for p in photos])
    steps = np.hypot(*np.diff(xy, axis=0).T) if len(photos) > 1 else np.zeros(0)
    limit = MAX_RUN_GAP * float(np.median(steps)) if len(steps) else 0.0
    runs = [[0]]
    for i in range(1, len(photos)):
        turn = abs((photos[i].yaw_deg - photos[i - 1].yaw_deg + 180.0) % 360.0 - 180.0)
        if turn < MAX_RUN_TURN_DEG and steps[i - 1] <= limit:
            runs[-1].append(i)
        else:
            runs.append([i])
    return runs


def _direction(photos: list[Photo], run: list[int]) -> np.ndarray:
    if len(run) > 1:
        a, b = photos[run[0]], photos[run[-1]]
        d = np.array([b.east_m - a.east_m, b.north_m - a.north_m])
        if np.hypot(*d) > 0:
            return d / np.hypot(*d)
    yaw = math.radians(photos[run[0]].yaw_deg)
    return np.array([math.sin(yaw), math.cos(yaw)])


def _overlaps(photos: list[Photo], runs: list[list[int]], fov: FieldOfView) -> list[dict]:
    xy = np.array([[p.east_m, p.north_m] for p in photos])
    dirs = [_direction(photos, run) for run in runs]
    per_lane = []
    cos_parallel = math.cos(math.radians(PARALLEL_DEG))
    for i, run in enumerate(runs):
        u = dirs[i]
        front = []
        for a, b in zip(run, run[1:], strict=False):
            d = abs(float(np.dot(xy[b] - xy[a], u)))
            along = nominal_footprint_m(fov, 0.5 * (photos[a].height_m + photos[b].height_m))[1]
            front.append(100.0 * (1.0 - d / along) if along > 0 else math.nan)
        side = []
        for k in run:
            across, along = nominal_footprint_m(fov, photos[k].height_m)
            best = math.inf
            for j, other in enumerate(runs):
                if j == i or abs(float(np.dot(dirs[j], u))) < cos_parallel:
                    continue
                v, c = dirs[j], xy[other[0]]
                rel = xy[k] - c
                s = abs(float(v[0] * rel[1] - v[1] * rel[0]))
                t = float(np.dot(rel, v))
                span = sorted(float(np.dot(xy[m] - c, v)) for m in (other[0], other[-1]))
                if s > 0.2 * across and span[0] - along / 2 <= t <= span[1] + along / 2:
                    best = min(best, s)
            if math.isfinite(best) and across > 0:
                side.append(100.0 * (1.0 - best / across))
        per_lane.append(
            {
                "lane": i + 1,
                "photos": len(run),
                "first_image": photos[run[0]].image,
                "front_overlap_pct": _spread(front),
                "side_overlap_pct": _spread(side),
                "_front": front,
                "_side": side,
            }
        )
    return per_lane


def to_latlon_ring(coords, origin) -> list[tuple[float, float]]:
    """(lon, lat) deg of east/north points (m) in the frame at ``origin`` (lat, lon, alt)."""
    en = np.asarray(coords, dtype=float)
    lat, lon, _ = pymap3d.enu2geodetic(en[:, 0], en[:, 1], 0.0, *origin)
    return [(float(a), float(b)) for a, b in zip(lon, lat, strict=True)]


def assess(
    photos: list[Photo],
    origin: tuple[float, float, float],
    field_latlon: list[tuple[float, float]] | None,
    fov: FieldOfView | None,
    camera: Camera | None = None,
) -> Quality:
    """The quality figures of a flight's photos over its field (``field_latlon``: (lat, lon) deg,
    may be None: no coverage), with footprints from ``fov`` and GSD from ``camera``."""
    heights = [p.height_m for p in photos]
    gsd = [camera.gsd_cm(h)[0] for h in heights] if camera is not None else []
    tilted = sum(1 for p in photos if max(abs(p.roll_deg), abs(p.pitch_deg)) > MAX_TILT_DEG)
    summary: dict = {
        "photos": len(photos),
        "footprints": sum(1 for p in photos if p.footprint_en is not None),
        "height_agl_m": _spread(heights),
        "gsd_cm": _spread(gsd),
        "tilted_photos": tilted,
        "max_tilt_deg": MAX_TILT_DEG,
    }
    runs = lanes_of(photos)
    if fov is not None and photos:
        per_lane = _overlaps(photos, runs, fov)
        front = [x for lane in per_lane for x in lane.pop("_front")]
        side = [x for lane in per_lane for x in lane.pop("_side")]
        fs, ss = _spread(front), _spread(side)
        summary.update(
            {
                "front_overlap_pct": fs,
                "side_overlap_pct": ss,
                "front_overlap_low": fs is not None and fs["median"] < FRONT_OVERLAP_MIN_PCT,
                "side_overlap_low": ss is not None and ss["median"] < SIDE_OVERLAP_MIN_PCT,
                "lanes": per_lane,
            }
        )
    quality = Quality(summary, None)
    if field_latlon:
        fe, fn = to_en([p[0] for p in field_latlon], [p[1] for p in field_latlon], origin)
        # overlay on a 1 mm grid, so edges that coincide up to rounding leave no zero-width slivers
        field_poly = set_precision(Polygon(np.column_stack([fe, fn])).buffer(0), GRID_M)
        quads = [Polygon(p.footprint_en) for p in photos if p.footprint_en is not None]
        union = unary_union(quads, grid_size=GRID_M) if quads else Polygon()
        covered = intersection(union, field_poly, grid_size=GRID_M)
        gaps = difference(field_poly, covered, grid_size=GRID_M)
        gap_polys = [g for g in getattr(gaps, "geoms", [gaps]) if isinstance(g, Polygon) and not g.is_empty]
        area = field_poly.area
        summary.update(
            {
                "field_area_m2": _r(area, 1),
                "covered_area_m2": _r(covered.area, 1),
                "coverage_pct": _r(100.0 * covered.area / area if area else math.nan, 3),
                "gap_area_m2": _r(sum(g.area for g in gap_polys), 1),
                "gaps": len(gap_polys),
            }
        )
        quality.field_en, quality.gaps_en = field_poly, gap_polys
    return quality


def gaps_geojson(q: Quality, origin: tuple[float, float, float]) -> dict:
    """The gaps as a GeoJSON FeatureCollection (lon/lat, counter-clockwise exteriors), each with its
    area (m²); the field area and coverage figure ride along as collection members."""
    features = []
    for n, gap in enumerate(q.gaps_en, 1):
        geo = Polygon(
            to_latlon_ring(gap.exterior.coords, origin),
            [to_latlon_ring(r.coords, origin) for r in gap.interiors],
        )
        features.append(
            {
                "type": "Feature",
                "geometry": mapping(orient(geo, sign=1.0)),
                "properties": {"gap": n, "area_m2": round(gap.area, 2)},
            }
        )
    return {
        "type": "FeatureCollection",
        "field_area_m2": q.summary.get("field_area_m2"),
        "coverage_pct": q.summary.get("coverage_pct"),
        "features": features,
    }
