"""Field polygons: read GeoJSON, KML, WKT or a QGC .plan survey, validate, and project to local ENU.

Geodetic polygons here are shapely geometries in (lon, lat) degrees, the GeoJSON/KML/WKT order.
The local frame is a tangent plane (pymap3d ENU) at the field's centroid and the home ground altitude:
x east, y north, metres. Holes are exclusion zones.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymap3d
import shapely
from shapely.geometry import MultiPolygon, Polygon, shape
from shapely.validation import explain_validity

from gcs.planning.errors import PlanningError

WGS84_NAMES = frozenset(
    {
        "urn:ogc:def:crs:OGC:1.3:CRS84",
        "urn:ogc:def:crs:OGC::CRS84",
        "OGC:CRS84",
        "EPSG:4326",
        "urn:ogc:def:crs:EPSG::4326",
        "CRS84",
    }
)
#: ring vertices closer than this (m) are one vertex (GIS exports repeat and jitter points)
MIN_VERTEX_SPACING_M = 0.5
MIN_FIELD_AREA_M2 = 1.0


@dataclass(frozen=True)
class Field:
    """A field in local ENU metres plus the geodetic origin of that frame.

    polygon: shapely Polygon or MultiPolygon in ENU metres (x east, y north); holes are exclusion zones.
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

    def geodetic(self) -> Polygon | MultiPolygon:
        """The polygon back in (lon, lat) degrees."""

        def back(coords):
            c = np.asarray(coords)
            lat, lon = self.to_geodetic(c[:, 0], c[:, 1])
            return np.column_stack([lon, lat])

        return shapely.transform(self.polygon, back)


def read_field(path: str | Path) -> Polygon | MultiPolygon:
    """Read a field file into a (lon, lat) shapely geometry; the format follows the file suffix."""
    path = Path(path)
    if not path.is_file():
        raise PlanningError(f"field file {str(path)!r} does not exist")
    text = path.read_text(encoding="utf-8")
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        geom = _from_geojson(text, path)
    elif suffix == ".kml":
        geom = _from_kml(text, path)
    elif suffix == ".wkt":
        geom = _from_wkt(text, path)
    elif suffix == ".plan":
        geom = _from_plan(text, path)
    else:
        raise PlanningError(
            f"field file {str(path)!r}: unknown format {suffix!r} (use .geojson, .kml, .wkt or .plan)"
        )
    return geom


def _polygons_only(geom, where: str) -> Polygon | MultiPolygon:
    polys = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon | MultiPolygon)]
    flat = [p for g in polys for p in getattr(g, "geoms", [g])]
    if not flat:
        raise PlanningError(f"{where}: no Polygon or MultiPolygon in it")
    return flat[0] if len(flat) == 1 else MultiPolygon(flat)


def _from_geojson(text: str, path: Path):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanningError(f"field file {str(path)!r} is not valid JSON: {exc}") from None
    crs = data.get("crs") if isinstance(data, dict) else None
    if crs is not None:
        name = (crs.get("properties") or {}).get("name") if isinstance(crs, dict) else None
        if name not in WGS84_NAMES:
            raise PlanningError(
                f"field file {str(path)!r}: unknown CRS {name or crs!r}; give WGS84 lon/lat (OGC:CRS84)"
            )
    kind = data.get("type") if isinstance(data, dict) else None
    if kind == "FeatureCollection":
        geoms = [f.get("geometry") for f in data.get("features", [])]
    elif kind == "Feature":
        geoms = [data.get("geometry")]
    else:
        geoms = [data]
    polys = []
    for g in geoms:
        if isinstance(g, dict) and g.get("type") in ("Polygon", "MultiPolygon"):
            _check_lonlat(g["coordinates"], path)
            try:
                polys.append(shape(g))
            except (ValueError, TypeError, IndexError) as exc:
                raise PlanningError(f"field file {str(path)!r}: bad {g['type']}: {exc}") from None
    if not polys:
        raise PlanningError(f"field file {str(path)!r}: no Polygon or MultiPolygon in it")
    return _polygons_only(shapely.GeometryCollection(polys), f"field file {str(path)!r}")


def _check_lonlat(coords, path: Path) -> None:
    pts = np.asarray([p[:2] for p in _flatten(coords)], dtype=float)
    if pts.size == 0:
        raise PlanningError(f"field file {str(path)!r}: the polygon has no vertices")
    if not np.all(np.isfinite(pts)):
        raise PlanningError(f"field file {str(path)!r}: a vertex is not a number")
    bad_lat = np.flatnonzero(np.abs(pts[:, 1]) > 90.0)
    if bad_lat.size:
        k = int(bad_lat[0])
        raise PlanningError(
            f"field file {str(path)!r}: latitude {float(pts[k, 1])!r} at vertex {k} is outside "
            "[-90, 90]; the order is lon,lat (swapped?)"
        )
    bad_lon = np.flatnonzero(np.abs(pts[:, 0]) > 180.0)
    if bad_lon.size:
        k = int(bad_lon[0])
        raise PlanningError(
            f"field file {str(path)!r}: longitude {float(pts[k, 0])!r} at vertex {k} is outside [-180, 180]"
        )


def _flatten(coords):
    if coords and isinstance(coords[0], int | float):
        yield coords
        return
    for c in coords:
        yield from _flatten(c)


def _from_kml(text: str, path: Path):
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise PlanningError(f"field file {str(path)!r} is not valid KML: {exc}") from None

    def ring(el):
        coords = [tuple(float(v) for v in tok.split(",")[:2]) for tok in (el.text or "").split()]
        _check_lonlat(coords, path)
        return coords

    polys = []
    for poly in root.iter():
        if not poly.tag.endswith("Polygon"):
            continue
        outer = [
            el
            for b in poly
            if b.tag.endswith("outerBoundaryIs")
            for el in b.iter()
            if el.tag.endswith("coordinates")
        ]
        inner = [
            el
            for b in poly
            if b.tag.endswith("innerBoundaryIs")
            for el in b.iter()
            if el.tag.endswith("coordinates")
        ]
        if outer:
            polys.append(Polygon(ring(outer[0]), [ring(el) for el in inner]))
    if not polys:
        raise PlanningError(f"field file {str(path)!r}: no Polygon in it")
    return polys[0] if len(polys) == 1 else MultiPolygon(polys)


def _from_wkt(text: str, path: Path):
    text = text.strip()
    if text.upper().startswith("SRID="):
        srid, _, text = text.partition(";")
        if srid.split("=", 1)[1].strip() != "4326":
            raise PlanningError(f"field file {str(path)!r}: unknown CRS {srid!r}; give WGS84 lon/lat (4326)")
    try:
        geom = shapely.from_wkt(text)
    except shapely.errors.GEOSException as exc:
        raise PlanningError(f"field file {str(path)!r} is not valid WKT: {exc}") from None
    geom = _polygons_only(geom, f"field file {str(path)!r}")
    _check_lonlat([list(c) for p in getattr(geom, "geoms", [geom]) for c in p.exterior.coords], path)
    return geom


def _from_plan(text: str, path: Path):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanningError(f"field file {str(path)!r} is not valid JSON: {exc}") from None
    items = (data.get("mission") or {}).get("items", []) if isinstance(data, dict) else []
    polys = []
    for item in items:
        if item.get("type") == "ComplexItem" and item.get("polygon"):
            latlon = item["polygon"]
            _check_lonlat([[p[1], p[0]] for p in latlon], path)
            polys.append(Polygon([(p[1], p[0]) for p in latlon]))
    if not polys:
        raise PlanningError(f"field file {str(path)!r}: no survey polygon in the plan")
    return polys[0] if len(polys) == 1 else MultiPolygon(polys)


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
