"""Shared field fixtures: polygons built in a local ENU frame and converted to (lon, lat) with pymap3d."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pymap3d
import pytest
from shapely.geometry import Polygon

LAT0, LON0, H0 = 45.3728, 8.2928, 130.0


def lonlat(ring):
    """(lon, lat) of ENU (east, north) metres around a fixed origin."""
    out = []
    for e, n in ring:
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, LAT0, LON0, H0)
        out.append((float(lon), float(lat)))
    return out


def polygon(ring, holes=()):
    return Polygon(lonlat(ring), [lonlat(h) for h in holes])


U_RING = [(0, 0), (200, 0), (200, 150), (140, 150), (140, 60), (60, 60), (60, 150), (0, 150)]
NOTCH_RING = [(60, 60), (140, 60), (140, 150), (60, 150)]
HOLE_OUTER = [(0, 0), (300, 0), (300, 200), (0, 200)]
HOLE_RING = [(120, 70), (180, 70), (180, 130), (120, 130)]


@pytest.fixture(scope="session")
def shapes():
    """Ring constants and the polygon builder (test modules cannot import conftest in importlib mode)."""
    return SimpleNamespace(
        polygon=polygon, U_RING=U_RING, NOTCH_RING=NOTCH_RING, HOLE_OUTER=HOLE_OUTER, HOLE_RING=HOLE_RING
    )


@pytest.fixture
def write_geojson(tmp_path):
    def write(poly: Polygon, name="field.geojson", crs=None):
        doc = {
            "type": "Feature",
            "properties": {},
            "geometry": {
                "type": "Polygon",
                "coordinates": [list(map(list, poly.exterior.coords))]
                + [list(map(list, r.coords)) for r in poly.interiors],
            },
        }
        if crs:
            doc["crs"] = {"type": "name", "properties": {"name": crs}}
        path = tmp_path / name
        path.write_text(json.dumps(doc))
        return path

    return write
