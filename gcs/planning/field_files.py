"""Field files as farm software stores them, read into named fields in WGS84 (lon, lat).

Formats, by suffix:

- ``.shp`` (with ``.dbf``, ``.shx`` and a ``.prj`` in any CRS), ``.gpkg``, ``.geojson``/``.json``,
  ``.kml``: read with pyogrio (GDAL), every polygon layer; each feature is one field, reprojected to
  WGS84 with pyproj. A file without a CRS is refused, never guessed (GeoJSON and KML are WGS84 by
  definition).
- ``.xml`` (ISO 11783-10 ``TASKDATA.XML``) or a ``.zip`` holding one: :mod:`gcs.planning.isoxml`.
- ``.wkt`` (optionally ``SRID=4326;``) and a QGC ``.plan`` survey: one field each.

A field's name is its first non-empty name-like attribute (:data:`NAME_KEYS`, any case), else
``<layer> <n>``. :func:`select` picks one field by name or by any attribute value.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyproj
import shapely
from shapely.geometry import MultiPolygon, Polygon

from gcs.planning.errors import PlanningError

#: attributes that name a field, in order of preference (compared case-insensitively)
NAME_KEYS = ("name", "field_name", "fieldname", "field", "designator", "title", "label", "id")
OGR_SUFFIXES = (".shp", ".gpkg", ".geojson", ".json", ".kml")
SUFFIXES = (*OGR_SUFFIXES, ".xml", ".zip", ".wkt", ".plan")
WGS84 = pyproj.CRS("EPSG:4326")


@dataclass(frozen=True)
class FieldRecord:
    """One field of a file: name, attributes (as text), boundary and no-fly zones, all (lon, lat).

    geometry: Polygon or MultiPolygon; holes are ground without crop. no_fly: polygons the aircraft
    must not enter (ISOXML obstacles).
    """

    name: str
    geometry: Polygon | MultiPolygon
    attributes: dict[str, str] = field(default_factory=dict)
    no_fly: tuple[Polygon, ...] = ()


def _where(path: Path) -> str:
    return f"field file {str(path)!r}"


def read_fields(path: str | Path) -> list[FieldRecord]:
    """Every field in a file (see the module docstring); bad files raise a one-line PlanningError."""
    path = Path(path)
    if not path.exists():
        raise PlanningError(f"{_where(path)} does not exist")
    if not path.is_file():
        raise PlanningError(f"{_where(path)} is not a file")
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise PlanningError(f"{_where(path)}: unknown format {suffix!r} (use {', '.join(SUFFIXES)})")
    if suffix in (".geojson", ".json", ".kml", ".xml", ".wkt", ".plan"):
        text = _utf8(path)
    if suffix in (".xml", ".zip"):
        from gcs.planning import isoxml

        records = isoxml.read(path)
    elif suffix == ".wkt":
        records = [FieldRecord(path.stem, _from_wkt(text, path))]
    elif suffix == ".plan":
        records = [FieldRecord(path.stem, _from_plan(text, path))]
    else:
        records = _from_ogr(path)
    if not records:
        raise PlanningError(f"{_where(path)}: no Polygon or MultiPolygon in it")
    for record in records:
        check_lonlat(record.geometry, path)
    return records


def _utf8(path: Path) -> str:
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanningError(f"{_where(path)} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise PlanningError(f"{_where(path)} cannot be read: {exc.strerror}") from None


def select(records: list[FieldRecord], path: str | Path, name: str | None) -> FieldRecord:
    """The one field called ``name`` (its name, or any attribute value; ``KEY=VALUE`` names the
    attribute); with ``name`` None the file must hold exactly one field."""
    where = _where(Path(path))
    if name is None:
        if len(records) == 1:
            return records[0]
        raise PlanningError(
            f"{where} holds {len(records)} fields; pick one with --field NAME or plan each with --all: "
            + ", ".join(repr(r.name) for r in records)
        )
    hits = [r for r in records if r.name == name]
    if not hits:
        key, eq, value = name.partition("=")
        if eq:
            hits = [r for r in records if _attr(r, key.strip()) == value.strip()]
        else:
            hits = [r for r in records if name in r.attributes.values()]
    if len(hits) == 1:
        return hits[0]
    listing = ", ".join(repr(r.name) for r in (hits or records))
    if not hits:
        raise PlanningError(f"{where}: no field {name!r}; the fields are {listing}")
    raise PlanningError(f"{where}: {len(hits)} fields match {name!r}: {listing}")


def _attr(record: FieldRecord, key: str) -> str | None:
    for k, v in record.attributes.items():
        if k.lower() == key.lower():
            return v
    return None


def file_stems(records: list[FieldRecord]) -> list[str]:
    """A distinct, file-name-safe stem for each field, from its name."""
    stems, seen = [], set()
    for record in records:
        base = re.sub(r"[^\w.-]+", "_", record.name, flags=re.UNICODE).strip("._") or "field"
        stem, n = base, 2
        while stem.lower() in seen:
            stem, n = f"{base}_{n}", n + 1
        seen.add(stem.lower())
        stems.append(stem)
    return stems


# ---------------------------------------------------------------- GDAL formats (pyogrio)


def _from_ogr(path: Path) -> list[FieldRecord]:
    import pyogrio
    from pyogrio import raw
    from pyogrio.errors import DataSourceError

    suffix = path.suffix.lower()
    if suffix == ".shp" and not path.with_suffix(".prj").is_file() and not path.with_suffix(".PRJ").is_file():
        raise PlanningError(f"{_where(path)} has no .prj beside it: its CRS is unknown (not guessed)")
    try:
        layers = [str(name) for name, kind in pyogrio.list_layers(path) if _polygonal(kind)]
    except DataSourceError as exc:
        raise PlanningError(f"{_where(path)} cannot be read: {_first_line(exc)}") from None
    records = []
    for layer in layers:
        # a shapefile without .cpg: GDAL would decode its .dbf as ISO-8859-1; pyshp and most tools
        # write UTF-8, so read UTF-8 and refuse what is not
        cpg = suffix == ".shp" and path.with_suffix(".cpg").is_file()
        encoding = "UTF-8" if suffix == ".shp" and not cpg else None
        try:
            meta, _, wkb, values = raw.read(path, layer=layer, encoding=encoding)
        except UnicodeDecodeError as exc:
            raise PlanningError(
                f"{_where(path)}: attributes are not UTF-8 (byte {exc.start}); "
                "add a .cpg naming the code page"
            ) from None
        except (DataSourceError, pyogrio.errors.DataLayerError) as exc:
            raise PlanningError(f"{_where(path)} cannot be read: {_first_line(exc)}") from None
        try:
            geoms = shapely.from_wkb(wkb)
        except shapely.errors.GEOSException as exc:
            raise PlanningError(f"{_where(path)}: a geometry is malformed ({_first_line(exc)})") from None
        geoms = _to_wgs84(geoms, meta.get("crs"), path)
        names = [str(n) for n in meta["fields"]]
        for i, geom in enumerate(geoms):
            poly = _polygonal_part(geom)
            if poly is None:
                continue
            attrs = {n: _text(col[i]) for n, col in zip(names, values, strict=True)}
            attrs = {k: v for k, v in attrs.items() if v != ""}
            records.append(FieldRecord(_name(attrs, f"{layer} {i + 1}"), poly, attrs))
    return records


def _first_line(exc: Exception) -> str:
    """GDAL's message, first line, without its advice on driver prefixes."""
    text = str(exc).strip()
    if not text:
        return type(exc).__name__
    return text.splitlines()[0].split("; It might help")[0].rstrip(".")


def _polygonal(kind) -> bool:
    kind = str(kind or "").lower()
    return "polygon" in kind or kind in ("unknown", "geometry", "geometrycollection", "none", "")


def _text(value) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return ""
    if isinstance(value, np.datetime64) and np.isnat(value):
        return ""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value).strip()


def _name(attrs: dict[str, str], fallback: str) -> str:
    lower = {k.lower(): v for k, v in attrs.items()}
    for key in NAME_KEYS:
        if lower.get(key):
            return lower[key]
    return fallback


def _polygonal_part(geom) -> Polygon | MultiPolygon | None:
    if geom is None or geom.is_empty:
        return None
    flat = [
        p for g in getattr(geom, "geoms", [geom]) for p in getattr(g, "geoms", [g]) if isinstance(p, Polygon)
    ]
    flat = [shapely.force_2d(p) for p in flat if not p.is_empty]
    if not flat:
        return None
    return flat[0] if len(flat) == 1 else MultiPolygon(flat)


def _to_wgs84(geoms: np.ndarray, crs_text, path: Path) -> np.ndarray:
    if not crs_text:
        raise PlanningError(f"{_where(path)} names no CRS: its coordinates cannot be placed (not guessed)")
    try:
        crs = pyproj.CRS.from_user_input(crs_text)
    except pyproj.exceptions.CRSError as exc:
        raise PlanningError(f"{_where(path)}: unreadable CRS ({_first_line(exc)})") from None
    if crs.equals(WGS84, ignore_axis_order=True):
        return geoms
    if not (crs.is_geographic or crs.is_projected):
        raise PlanningError(f"{_where(path)}: CRS {crs.name!r} is neither geographic nor projected")
    if crs.is_projected:
        xy = shapely.get_coordinates(geoms)
        if xy.size and np.all(np.abs(xy[:, 0]) <= 180.0) and np.all(np.abs(xy[:, 1]) <= 90.0):
            raise PlanningError(
                f"{_where(path)}: coordinates look like degrees but the CRS {crs.name!r} is in metres "
                "(wrong CRS?)"
            )
    try:
        transformer = pyproj.Transformer.from_crs(crs, WGS84, always_xy=True)
    except pyproj.exceptions.ProjError as exc:
        raise PlanningError(f"{_where(path)}: no transformation from {crs.name!r} to WGS84 ({exc})") from None

    def fwd(coords):
        lon, lat = transformer.transform(coords[:, 0], coords[:, 1], errcheck=False)
        return np.column_stack([lon, lat])

    out = shapely.transform(geoms, fwd)
    if not np.all(np.isfinite(shapely.get_coordinates(out))):
        raise PlanningError(f"{_where(path)}: coordinates fall outside the CRS {crs.name!r} (wrong CRS?)")
    return out


# ---------------------------------------------------------------- WKT, QGC .plan


def _from_wkt(text: str, path: Path):
    text = text.strip()
    if text.upper().startswith("SRID="):
        srid, _, text = text.partition(";")
        if srid.split("=", 1)[1].strip() != "4326":
            raise PlanningError(f"{_where(path)}: unknown CRS {srid!r}; give WGS84 lon/lat (4326)")
    try:
        geom = shapely.from_wkt(text)
    except shapely.errors.GEOSException as exc:
        raise PlanningError(f"{_where(path)} is not valid WKT: {exc}") from None
    poly = _polygonal_part(geom)
    if poly is None:
        raise PlanningError(f"{_where(path)}: no Polygon or MultiPolygon in it")
    return poly


def _from_plan(text: str, path: Path):
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanningError(f"{_where(path)} is not valid JSON: {exc}") from None
    mission = data.get("mission") if isinstance(data, dict) else None
    items = mission.get("items") if isinstance(mission, dict) else None
    polys = []
    for index, item in enumerate(items if isinstance(items, list) else []):
        if isinstance(item, dict) and item.get("type") == "ComplexItem" and item.get("polygon"):
            try:
                polys.append(Polygon([(float(p[1]), float(p[0])) for p in item["polygon"]]))
            except (TypeError, ValueError, IndexError, KeyError, shapely.errors.GEOSException) as exc:
                raise PlanningError(
                    f"{_where(path)}: mission item {index}: polygon is not [[lat, lon], ...] ({exc})"
                ) from None
    if not polys:
        raise PlanningError(f"{_where(path)}: no survey polygon in the plan")
    return polys[0] if len(polys) == 1 else MultiPolygon(polys)


def check_lonlat(geom, path: Path) -> None:
    """Refuse non-finite vertices and latitudes or longitudes out of range (swapped axes, wrong CRS)."""
    pts = shapely.get_coordinates(geom)
    where = _where(path)
    if pts.size == 0:
        raise PlanningError(f"{where}: the polygon has no vertices")
    if not np.all(np.isfinite(pts)):
        raise PlanningError(f"{where}: a vertex is not a number")
    bad_lat = np.flatnonzero(np.abs(pts[:, 1]) > 90.0)
    if bad_lat.size:
        k = int(bad_lat[0])
        raise PlanningError(
            f"{where}: latitude {float(pts[k, 1])!r} at vertex {k} is outside "
            "[-90, 90]; the order is lon,lat (swapped?)"
        )
    bad_lon = np.flatnonzero(np.abs(pts[:, 0]) > 180.0)
    if bad_lon.size:
        k = int(bad_lon[0])
        raise PlanningError(f"{where}: longitude {float(pts[k, 0])!r} at vertex {k} is outside [-180, 180]")


def read_field(path: str | Path, name: str | None = None) -> Polygon | MultiPolygon:
    """The (lon, lat) boundary of one field of a file (see :func:`select` for ``name``)."""
    return select(read_fields(path), path, name).geometry
