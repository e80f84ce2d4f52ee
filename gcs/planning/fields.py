"""Field polygons: validate and project to local ENU (reading files is gcs.planning.field_files).

Geodetic polygons here are shapely geometries in (lon, lat) degrees, the GeoJSON/KML/WKT order.
The local frame is a tangent plane (pymap3d ENU) at the field's centroid and the home ground altitude:
x east, y north, metres. Holes are ground without crop (overflown); no-fly zones are separate polygons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.validation import explain_validity

from gcs.planning.errors import PlanningError

#: ring vertices closer than this (m) are one vertex (GIS exports repeat and jitter points)
MIN_VERTEX_SPACING_M = 0.5
MIN_FIELD_AREA_M2 = 1.0


@dataclass(frozen=True)
class Field:
    """A field in local ENU metres plus the geodetic origin of that frame.

    polygon: shapely Polygon or MultiPolygon in ENU metres (x east, y north); holes are ground
    without crop (a pond, a farmyard), overflown and left out of the coverage.
    origin: (lat_deg, lon_deg, alt_m AMSL) of the ENU origin (the centroid, at home ground altitude).
    """

    polygon: Polygon | MultiPolygon
    origin: tuple[float, float, float]

    def to_geodetic(self, east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg) of ENU points on the ground plane; heights come from the mission frame."""
        lat, lon, _ = pymap3d.enu2geodetic(
            np.asarray(east_m, float), np.asarray(north_m, float), 0.0, *self.origin
        )
        return np.asarray(lat), np.asarray(lon)

    def to_enu(self, lat_deg, lon_deg) -> tuple[np.ndarray, np.ndarray]:
        """(east_m, north_m) of geodetic points at the origin's altitude."""
        e, n, _ = pymap3d.geodetic2enu(
            np.asarray(lat_deg, float), np.asarray(lon_deg, float), self.origin[2], *self.origin
        )
        return np.asarray(e), np.asarray(n)

    def local_zones(self, zones) -> Polygon | MultiPolygon | None:
        """(lon, lat) no-fly polygons in this frame as one valid ENU geometry; None when there are none."""
        if not zones:
            return None

        def fwd(coords):
            e, n = self.to_enu(coords[:, 1], coords[:, 0])
            return np.column_stack([e, n])

        local = [shapely.make_valid(shapely.transform(z, fwd)) for z in zones]
        merged = _polygons_only(shapely.union_all(local), "the no-fly zones")
        if merged.area < MIN_FIELD_AREA_M2:
            raise PlanningError(f"the no-fly zones are degenerate (area {merged.area:.3g} m2)")
        return merged

    def geodetic(self) -> Polygon | MultiPolygon:
        """The polygon back in (lon, lat) degrees."""

        def back(coords):
            c = np.asarray(coords)
            lat, lon = self.to_geodetic(c[:, 0], c[:, 1])
            return np.column_stack([lon, lat])

        return shapely.transform(self.polygon, back)


def _polygons_only(geom, where: str) -> Polygon | MultiPolygon:
    polys = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon | MultiPolygon)]
    flat = [p for g in polys for p in getattr(g, "geoms", [g])]
    if not flat:
        raise PlanningError(f"{where}: no Polygon or MultiPolygon in it")
    return flat[0] if len(flat) == 1 else MultiPolygon(flat)


def project(
    geom: Polygon | MultiPolygon, ground_altitude_m: float, repair: bool = False
) -> tuple[Field, list]:
    """Project a (lon, lat) polygon to ENU at its centroid, validate it, and return (field, warnings).

    A self-intersecting polygon is refused with the reason, or repaired with shapely.make_valid when
    ``repair`` (then a warning says so). Degenerate fields are refused.
    """
    warnings: list[str] = []
    if geom.is_empty:
        raise PlanningError("the field polygon is empty")
    # an invalid ring's signed areas can cancel and throw the centroid anywhere: use its box centre
    c = geom.centroid if geom.is_valid else geom.envelope.centroid
    origin = (float(c.y), float(c.x), float(ground_altitude_m))

    def fwd(coords):
        e, n, _ = pymap3d.geodetic2enu(coords[:, 1], coords[:, 0], ground_altitude_m, *origin)
        return np.column_stack([e, n])

    local = shapely.transform(geom, fwd)
    local = shapely.remove_repeated_points(local, MIN_VERTEX_SPACING_M)
    if not local.is_valid:
        reason = explain_validity(local)
        if not repair:
            where = _reason_lonlat(reason, origin)
            raise PlanningError(
                f"the field polygon is invalid ({where}); `cropwing plan --repair` fixes it with make_valid"
            )
        fixed = _polygons_only(shapely.make_valid(local), "the repaired field")
        warnings.append(
            f"the field polygon was invalid ({_reason_lonlat(reason, origin)}); repaired into "
            f"{len(getattr(fixed, 'geoms', [fixed]))} part(s), {fixed.area:.0f} m2"
        )
        local = fixed
    if local.area < MIN_FIELD_AREA_M2:
        raise PlanningError(f"the field polygon is degenerate (area {local.area:.3g} m2)")
    return Field(local, origin), warnings


def _reason_lonlat(reason: str, origin) -> str:
    """shapely's reason with its ENU point rewritten as lat, lon degrees for the user."""
    if "[" not in reason:
        return reason
    head, _, tail = reason.partition("[")
    try:
        e, n = (float(v) for v in tail.rstrip("]").split())
    except ValueError:
        return reason
    lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *origin)
    return f"{head.strip()} at lat {float(lat):.7f}, lon {float(lon):.7f}"


def min_width_m(poly: Polygon | MultiPolygon) -> float:
    """Narrowest width (m) of the field's convex hull (rotating calipers via the minimum rectangle)."""
    rect = shapely.minimum_rotated_rectangle(poly)
    if not isinstance(rect, Polygon):
        return 0.0
    xy = np.asarray(rect.exterior.coords)
    sides = np.hypot(*np.diff(xy[:3], axis=0).T)
    return float(min(sides))
