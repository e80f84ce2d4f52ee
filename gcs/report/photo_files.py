"""The photo table as the files photogrammetry and GIS tools read: ``photos.csv``, OpenDroneMap's
``geo.txt``, and photo centres and footprints as GeoJSON (RFC 7946) and KML 2.2.

- ``photos.csv``: one row per photo, a header line naming the columns with their units; footprint
  corners fp1..fp4 (front-right, front-left, back-left, back-right of the image) as lat/lon degrees,
  empty without a sensor model.
- ``geo.txt`` (OpenDroneMap ``--geo``): first line ``EPSG:4326``, then per image
  ``IMG_0001.JPG lon lat alt yaw pitch roll`` (degrees, metres AMSL). The angles follow ODM's and
  Pix4D's convention for a camera looking down with the image top toward the nose: yaw 0 = image top
  north, pitch 0 = nadir (nose up looks forward), roll 0 = wings level; for a body-fixed camera these
  are the aircraft's heading, pitch and roll.
- ``photos.geojson``: a Point per photo centre and a Polygon per footprint (counter-clockwise), with
  the image name, time and heights as properties.
- ``photos.kml``: the same in two folders, built with ElementTree; centres at their AMSL altitude,
  footprints clamped to the ground.
"""

from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ET
from pathlib import Path

from shapely.geometry import Polygon, mapping
from shapely.geometry.polygon import orient

from gcs.report.photos import Photo

KML_NS = "http://www.opengis.net/kml/2.2"
CSV_COLUMNS = (
    "image",
    "index",
    "time_s",
    "time_usec",
    "lat_deg",
    "lon_deg",
    "alt_amsl_m",
    "height_agl_m",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    *(f"fp{i}_{axis}_deg" for i in range(1, 5) for axis in ("lat", "lon")),
)
GEO_TXT_CRS = "EPSG:4326"


def _corner_cells(p: Photo) -> list:
    if p.footprint_latlon is None:
        return [""] * 8
    return [f"{v:.8f}" for corner in p.footprint_latlon for v in corner]


def write_csv(photos: list[Photo], path: Path) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for p in photos:
            w.writerow(
                [
                    p.image,
                    p.index,
                    f"{p.time_s:.3f}",
                    "" if p.time_usec is None else p.time_usec,
                    f"{p.lat:.8f}",
                    f"{p.lon:.8f}",
                    f"{p.alt_amsl_m:.3f}",
                    f"{p.height_m:.3f}",
                    f"{p.roll_deg:.3f}",
                    f"{p.pitch_deg:.3f}",
                    f"{p.yaw_deg:.3f}",
                    *_corner_cells(p),
                ]
            )
    return path


def write_geo_txt(photos: list[Photo], path: Path) -> Path:
    lines = [GEO_TXT_CRS]
    for p in photos:
        angles = f"{p.yaw_deg:.3f} {p.pitch_deg:.3f} {p.roll_deg:.3f}"
        lines.append(f"{p.image} {p.lon:.8f} {p.lat:.8f} {p.alt_amsl_m:.3f} {angles}")
    path.write_text("\n".join(lines) + "\n")
    return path


def footprint_polygon(p: Photo) -> Polygon | None:
    """The footprint as a lon/lat shapely Polygon with a counter-clockwise exterior (RFC 7946)."""
    if p.footprint_latlon is None:
        return None
    return orient(Polygon([(lon, lat) for lat, lon in p.footprint_latlon]), sign=1.0)


def _properties(p: Photo, kind: str) -> dict:
    return {
        "kind": kind,
        "image": p.image,
        "time_s": round(p.time_s, 3),
        "alt_amsl_m": round(p.alt_amsl_m, 3),
        "height_agl_m": round(p.height_m, 3),
    }


def write_geojson(photos: list[Photo], path: Path) -> Path:
    features = [
        {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [p.lon, p.lat, p.alt_amsl_m]},
            "properties": _properties(p, "centre"),
        }
        for p in photos
    ]
    for p in photos:
        poly = footprint_polygon(p)
        if poly is not None:
            features.append(
                {"type": "Feature", "geometry": mapping(poly), "properties": _properties(p, "footprint")}
            )
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return path


def _sub(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
    el = ET.SubElement(parent, f"{{{KML_NS}}}{tag}")
    if text is not None:
        el.text = text
    return el


def write_kml(photos: list[Photo], path: Path, title: str) -> Path:
    ET.register_namespace("", KML_NS)
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(root, "Document")
    _sub(doc, "name", title)
    centres, prints = _sub(doc, "Folder"), _sub(doc, "Folder")
    _sub(centres, "name", "photo centres")
    _sub(prints, "name", "photo footprints")
    for p in photos:
        mark = _sub(centres, "Placemark")
        _sub(mark, "name", p.image)
        _sub(mark, "description", f"t = {p.time_s:.2f} s, {p.height_m:.1f} m above ground")
        point = _sub(mark, "Point")
        _sub(point, "altitudeMode", "absolute")
        _sub(point, "coordinates", f"{p.lon:.8f},{p.lat:.8f},{p.alt_amsl_m:.2f}")
        poly = footprint_polygon(p)
        if poly is None:
            continue
        mark = _sub(prints, "Placemark")
        _sub(mark, "name", p.image)
        polygon = _sub(mark, "Polygon")
        _sub(polygon, "altitudeMode", "clampToGround")
        ring = _sub(_sub(polygon, "outerBoundaryIs"), "LinearRing")
        _sub(ring, "coordinates", " ".join(f"{x:.8f},{y:.8f},0" for x, y in poly.exterior.coords))
    tree = ET.ElementTree(root)
    ET.indent(tree)
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    return path


def write_photo_files(photos: list[Photo], out_dir: Path, title: str) -> dict[str, Path]:
    """All four files into ``out_dir`` (created); returns {name: path}."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return {
        "photos_csv": write_csv(photos, out_dir / "photos.csv"),
        "geo_txt": write_geo_txt(photos, out_dir / "geo.txt"),
        "photos_geojson": write_geojson(photos, out_dir / "photos.geojson"),
        "photos_kml": write_kml(photos, out_dir / "photos.kml", title),
    }
