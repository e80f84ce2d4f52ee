"""ISO 11783-10 TaskData (ISOXML): partfields (``PFD``) with their boundaries, holes and obstacles.

Read with lxml from ``TASKDATA.XML`` or a ``.zip`` holding ``TASKDATA/TASKDATA.XML``. Tags are three
letters, attributes one letter; a point ``PNT`` holds latitude in ``C`` and longitude in ``D``
(decimal degrees, WGS84). Rings (``LSG``) close implicitly and may wind either way.

Per partfield (its name is ``C``, the designator, its attributes ``A`` id and ``B`` code):

- ``PLN A=1`` (partfield boundary): its ``LSG A=1`` rings are field pieces (several in version 3),
  its ``LSG A=2`` rings holes in the piece that holds them;
- ``PLN A=3, 4, 5, 11, 12`` (water, building, road, buffer zone, windbreak): ground without crop,
  cut out of the field and overflown;
- ``PLN A=6`` (obstacle) and any ``LSG A=9`` (obstacle) ring: no-fly zones.

Obstacle points (``PNT A=5``) carry no extent and are not read.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import shapely
from lxml import etree
from shapely.geometry import MultiPolygon, Polygon

from gcs.planning.errors import PlanningError
from gcs.planning.field_files import FieldRecord

BOUNDARY = "1"
NO_CROP = frozenset({"3", "4", "5", "11", "12"})
OBSTACLE_PLN = "6"
EXTERIOR, INTERIOR, OBSTACLE_LSG = "1", "2", "9"
#: the TaskData file's name inside a zip (ISO 11783-10 places it in a TASKDATA folder)
TASKDATA_NAME = "TASKDATA.XML"


def _where(path: Path) -> str:
    return f"field file {str(path)!r}"


def _document(path: Path) -> bytes:
    if path.suffix.lower() != ".zip":
        return path.read_bytes()
    try:
        with zipfile.ZipFile(path) as zf:
            names = [n for n in zf.namelist() if n.rsplit("/", 1)[-1].upper() == TASKDATA_NAME]
            if not names:
                raise PlanningError(f"{_where(path)}: no {TASKDATA_NAME} in the zip")
            return zf.read(min(names, key=len))
    except zipfile.BadZipFile as exc:
        raise PlanningError(f"{_where(path)} is not a readable zip: {exc}") from None


def read(path: Path) -> list[FieldRecord]:
    """Every partfield of a TaskData file as a FieldRecord (see the module docstring)."""
    data = _document(path)
    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise PlanningError(f"{_where(path)} is not valid XML: {exc}") from None
    if etree.QName(root).localname != "ISO11783_TaskData":
        raise PlanningError(f"{_where(path)}: root element is not ISO11783_TaskData")
    records = []
    for n, pfd in enumerate(root.iter("PFD"), start=1):
        name = pfd.get("C") or pfd.get("A") or f"PFD {n}"
        pieces, holes, no_crop, no_fly = [], [], [], []
        for pln in pfd.iter("PLN"):
            kind = pln.get("A")
            for lsg in pln.iter("LSG"):
                ring = _ring(lsg, path, name)
                if ring is None:
                    continue
                if lsg.get("A") == OBSTACLE_LSG or kind == OBSTACLE_PLN:
                    no_fly.append(ring)
                elif kind == BOUNDARY:
                    (
                        pieces if lsg.get("A") == EXTERIOR else holes if lsg.get("A") == INTERIOR else []
                    ).append(ring)
                elif kind in NO_CROP:
                    no_crop.append(ring)
        if not pieces:
            continue
        geom = shapely.union_all([shapely.make_valid(p) for p in pieces])
        cut = [*holes, *no_crop]
        if cut:
            geom = geom.difference(shapely.union_all([shapely.make_valid(c) for c in cut]))
        polys = [p for p in getattr(geom, "geoms", [geom]) if isinstance(p, Polygon) and not p.is_empty]
        if not polys:
            raise PlanningError(f"{_where(path)}: partfield {name!r} has no area left after its holes")
        attrs = {k: v for k, v in (("id", pfd.get("A")), ("code", pfd.get("B")), ("designator", name)) if v}
        records.append(
            FieldRecord(name, polys[0] if len(polys) == 1 else MultiPolygon(polys), attrs, tuple(no_fly))
        )
    return records


def _ring(lsg, path: Path, field_name: str) -> Polygon | None:
    points = []
    for pnt in lsg.iter("PNT"):
        try:
            points.append((float(pnt.get("D")), float(pnt.get("C"))))
        except (TypeError, ValueError):
            raise PlanningError(
                f"{_where(path)}: partfield {field_name!r}: point {pnt.get('A')!r} lacks a numeric "
                "latitude C / longitude D"
            ) from None
    if len(points) < 3:
        return None
    return Polygon(points)
