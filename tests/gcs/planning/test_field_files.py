"""Field boundaries as farm software stores them, written with the formats' own libraries (pyshp,
pyogrio, lxml) and planned: Shapefile in UTM, GeoPackage, multi-field GeoJSON and KML, ISOXML TaskData."""

import dataclasses
import json
import zipfile

import numpy as np
import pyogrio.raw
import pyproj
import pytest
import shapefile
import shapely
from lxml import etree
from shapely.geometry import LineString, MultiPolygon, Polygon

from gcs.planning import PlanningError, default_scenario, plan_survey, read_fields
from gcs.planning.cli import main

OUTER = [(0, 0), (300, 0), (300, 200), (0, 200)]
POND = [(120, 70), (180, 70), (180, 130), (120, 130)]
#: fields of the multi-field files: name -> (outer ring, holes), ENU metres around the shared origin
FIELDS = {
    "Back forty": ([(0, 0), (300, 0), (300, 200), (0, 200)], [POND]),
    "Long acre": ([(500, 0), (900, 0), (900, 120), (500, 120)], []),
    "Triangle": ([(0, 400), (250, 400), (0, 600)], []),
}
TOLERANCE_M = 0.5


def _hausdorff_m(plan, lonlat_geom) -> float:
    """Hausdorff distance (m) between the planned field and a (lon, lat) source polygon, in the plan's
    frame."""

    def fwd(c):
        e, n = plan.field.to_enu(c[:, 1], c[:, 0])
        return np.column_stack([e, n])

    return float(
        shapely.hausdorff_distance(plan.field.polygon, shapely.transform(lonlat_geom, fwd), densify=0.1)
    )


def _plan_file(path, name=None):
    scenario = dataclasses.replace(default_scenario(), field_path=path, field_name=name)
    return plan_survey(scenario)


# ---------------------------------------------------------------- Shapefile, any CRS


def _write_shapefile(base, polygons, crs, names=None, encoding="utf-8", cpg=True):
    """A polygon shapefile via pyshp; the .prj is the CRS as ESRI WKT1 (pyshp writes none)."""
    to_crs = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    with shapefile.Writer(str(base), shapeType=shapefile.POLYGON, encoding=encoding) as w:
        w.field("NAME", "C", size=50)
        w.field("CROP", "C", size=20)
        for i, poly in enumerate(polygons):
            proj = shapely.transform(poly, lambda c: np.column_stack(to_crs.transform(c[:, 0], c[:, 1])))
            w.shape(shapely.geometry.mapping(proj))  # a GeoJSON-like shape: pyshp orients the rings
            w.record((names or [f"f{i}"] * len(polygons))[i], "wheat")
    base.with_suffix(".prj").write_text(pyproj.CRS(crs).to_wkt("WKT1_ESRI"))
    if cpg:
        base.with_suffix(".cpg").write_text("UTF-8")
    return base.with_suffix(".shp")


def test_shapefile_in_utm_32n_is_reprojected_and_planned(tmp_path, shapes):
    source = shapes.polygon(OUTER, [POND])
    shp = _write_shapefile(tmp_path / "farm", [source], "EPSG:25832", names=["Größe Wiese"])
    assert "ETRS_1989_UTM_Zone_32N" in shp.with_suffix(".prj").read_text()
    (record,) = read_fields(shp)
    assert record.name == "Größe Wiese" and record.attributes["CROP"] == "wheat"
    plan = _plan_file(shp)
    assert _hausdorff_m(plan, source) < TOLERANCE_M
    assert len(plan.field.polygon.interiors) == 1
    assert plan.summary["coverage_pct"] >= 99.0


def test_shapefile_cli_names_outputs_after_the_field(tmp_path, shapes, capsys):
    names = ["North", "South"]
    polys = [shapes.polygon(FIELDS["Back forty"][0]), shapes.polygon(FIELDS["Long acre"][0])]
    shp = _write_shapefile(tmp_path / "two", polys, "EPSG:32632", names=names)
    out = tmp_path / "out"
    assert main([str(shp), "--field", "South", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["name"] == "South" and sorted(p.name for p in out.iterdir()) == [
        "South.geojson",
        "South.plan",
        "South.waypoints",
    ]


# ---------------------------------------------------------------- GeoPackage, GeoJSON, KML via pyogrio


def _write_ogr(path, driver, shapes):
    geoms = [shapes.polygon(ring, holes) for ring, holes in FIELDS.values()]
    names = np.array(list(FIELDS), dtype=object)
    ids = np.array(["F-101", "F-102", "F-103"], dtype=object)
    fields = ["Name" if driver == "KML" else "name", "farm_id"]
    pyogrio.raw.write(
        path,
        shapely.to_wkb(np.array(geoms, dtype=object)),
        field_data=[names, ids],
        fields=fields,
        crs="EPSG:4326",
        geometry_type="Polygon",
        driver=driver,
    )
    return path


@pytest.mark.parametrize(
    "suffix, driver",
    [(".gpkg", "GPKG"), (".geojson", "GeoJSON"), (".kml", "KML")],
    ids=["gpkg", "geojson", "kml"],
)
def test_multi_field_files_plan_the_field_asked_for(tmp_path, suffix, driver, shapes):
    path = _write_ogr(tmp_path / f"farm{suffix}", driver, shapes)
    records = read_fields(path)
    assert [r.name for r in records] == list(FIELDS)
    for name, (ring, holes) in FIELDS.items():
        plan = _plan_file(path, name)
        assert _hausdorff_m(plan, shapes.polygon(ring, holes)) < TOLERANCE_M
        assert plan.summary["coverage_pct"] >= 99.0
    # by an attribute value, and by KEY=VALUE
    assert _plan_file(path, "F-102").summary["field"]["area_m2"] == pytest.approx(400 * 120, rel=1e-4)
    assert _plan_file(path, "farm_id=F-103").summary["field"]["area_m2"] == pytest.approx(
        250 * 200 / 2, rel=1e-4
    )


def _bad(capsys, argv, *fragments):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def test_several_fields_without_a_choice_list_them(tmp_path, capsys, shapes):
    gpkg = _write_ogr(tmp_path / "farm.gpkg", "GPKG", shapes)
    out = tmp_path / "out"
    _bad(
        capsys, [str(gpkg), "--out", str(out)], str(gpkg), "3 fields", "'Back forty', 'Long acre', 'Triangle'"
    )
    _bad(capsys, [str(gpkg), "--field", "Nope", "--out", str(out)], "no field 'Nope'", "'Triangle'")
    assert not out.exists()


def test_all_plans_every_field_into_its_own_files(tmp_path, capsys, shapes):
    gpkg = _write_ogr(tmp_path / "farm.gpkg", "GPKG", shapes)
    out = tmp_path / "out"
    assert main([str(gpkg), "--all", "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [f["name"] for f in doc["fields"]] == list(FIELDS)
    stems = ["Back_forty", "Long_acre", "Triangle"]
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{s}.{x}" for s in stems for x in ("geojson", "plan", "waypoints")
    )
    for entry, stem in zip(doc["fields"], stems, strict=True):
        plan = json.loads((out / f"{stem}.plan").read_text())
        (ring,) = [i["polygon"] for i in plan["mission"]["items"] if i["type"] == "ComplexItem"]
        lat, lon = np.mean(ring, axis=0)
        assert entry["field"]["origin_lat_deg"] == pytest.approx(lat, abs=2e-3)
        assert entry["field"]["origin_lon_deg"] == pytest.approx(lon, abs=3e-3)


def test_a_multipolygon_field_is_one_mission_over_each_part(tmp_path, shapes):
    parts = [shapes.polygon(FIELDS["Back forty"][0], []), shapes.polygon(FIELDS["Long acre"][0], [])]
    path = tmp_path / "parts.geojson"
    pyogrio.raw.write(
        path,
        shapely.to_wkb(np.array([MultiPolygon(parts)], dtype=object)),
        field_data=[np.array(["Split field"], dtype=object)],
        fields=["name"],
        crs="EPSG:4326",
        geometry_type="MultiPolygon",
        driver="GeoJSON",
    )
    plan = _plan_file(path)
    assert _hausdorff_m(plan, MultiPolygon(parts)) < TOLERANCE_M
    assert plan.summary["coverage_pct"] >= 99.0

    def part_of(lane):
        mid = LineString([lane.start, lane.end]).centroid
        return min(range(2), key=lambda k: plan.field.polygon.geoms[k].distance(mid))

    sequence = [part_of(lane) for lane in plan.lanes]
    assert set(sequence) == {0, 1}
    # all of one part, one transit, then all of the other; each part at its own best bearing
    assert sum(a != b for a, b in zip(sequence[:-1], sequence[1:], strict=True)) == 1
    assert [p["lanes"] for p in plan.summary["parts"]] == [
        sequence.count(sequence[0]),
        sequence.count(1 - sequence[0]),
    ]


# ---------------------------------------------------------------- ISO 11783-10 TaskData (lxml)


def _pnt_ring(parent, lonlat_ring, lsg_type):
    lsg = etree.SubElement(parent, "LSG", A=str(lsg_type))
    for lon, lat in list(lonlat_ring.coords)[:-1]:  # rings close implicitly
        etree.SubElement(lsg, "PNT", A="2", C=f"{lat:.9f}", D=f"{lon:.9f}")


def _taskdata(fields, obstacle=None) -> bytes:
    root = etree.Element(
        "ISO11783_TaskData",
        VersionMajor="4",
        VersionMinor="3",
        ManagementSoftwareManufacturer="cropwing tests",
        ManagementSoftwareVersion="1",
        DataTransferOrigin="1",
    )
    etree.SubElement(root, "CTR", A="CTR1", B="Farmer")
    etree.SubElement(root, "FRM", A="FRM1", B="Home farm", I="CTR1")
    for k, (name, poly) in enumerate(fields.items(), start=1):
        pfd = etree.SubElement(root, "PFD", A=f"PFD{k}", C=name, D=str(round(poly.area)), E="CTR1", F="FRM1")
        pln = etree.SubElement(pfd, "PLN", A="1")
        _pnt_ring(pln, poly.exterior, 1)
        for ring in poly.interiors:
            _pnt_ring(pln, ring, 2)
        if obstacle is not None and k == 1:
            _pnt_ring(etree.SubElement(pfd, "PLN", A="6", B="mast"), obstacle.exterior, 1)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


MAST = [(230, 20), (260, 20), (260, 50), (230, 50)]


def test_isoxml_partfields_with_a_hole_and_an_obstacle(tmp_path, capsys, shapes):
    back = shapes.polygon(*FIELDS["Back forty"])
    long_acre = shapes.polygon(*FIELDS["Long acre"])
    mast = shapes.polygon(MAST, [])
    xml = tmp_path / "TASKDATA" / "TASKDATA.XML"
    xml.parent.mkdir()
    xml.write_bytes(_taskdata({"Back forty": back, "Long acre": long_acre}, obstacle=mast))
    records = read_fields(xml)
    assert [(r.name, len(r.no_fly)) for r in records] == [("Back forty", 1), ("Long acre", 0)]
    plan = _plan_file(xml, "Back forty")
    assert _hausdorff_m(plan, back) < TOLERANCE_M  # the hole too: Hausdorff compares every ring
    assert len(plan.field.polygon.interiors) == 1
    # the obstacle is a no-fly zone: never entered, its cost reported
    zone = plan.no_fly
    assert zone is not None and zone.area == pytest.approx(900.0, rel=1e-3)
    assert not LineString(plan.path).intersects(zone)
    assert plan.summary["no_fly"]["zones"] == 1
    # the same from a zip, through the command line
    archive = tmp_path / "taskdata.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.write(xml, "TASKDATA/TASKDATA.XML")
    assert main([str(archive), "--field", "PFD2", "--out", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["name"] == "Long acre" and "no_fly" not in summary


# ---------------------------------------------------------------- bad files: exit 2, one line naming the file


def test_bad_field_files_are_refused_in_one_line(tmp_path, capsys, shapes):
    out = str(tmp_path / "out")
    garbage = tmp_path / "garbage.shp"
    garbage.write_bytes(b"\x00\x01not a shapefile" * 10)
    garbage.with_suffix(".prj").write_text(pyproj.CRS("EPSG:32632").to_wkt("WKT1_ESRI"))
    _bad(capsys, [str(garbage), "--out", out], str(garbage), "cannot be read")

    no_prj = _write_shapefile(tmp_path / "noprj", [shapes.polygon(OUTER)], "EPSG:32632")
    no_prj.with_suffix(".prj").unlink()
    _bad(capsys, [str(no_prj), "--out", out], str(no_prj), "no .prj")

    # degrees written with a metre CRS's .prj: the wrong CRS is named, not flown
    wrong = _write_shapefile(tmp_path / "wrong", [shapes.polygon(OUTER)], "EPSG:4326")
    wrong.with_suffix(".prj").write_text(pyproj.CRS("EPSG:32632").to_wkt("WKT1_ESRI"))
    _bad(capsys, [str(wrong), "--out", out], str(wrong), "wrong CRS")

    latin = _write_shapefile(
        tmp_path / "latin", [shapes.polygon(OUTER)], "EPSG:32632", ["Größe"], "latin-1", False
    )
    _bad(capsys, [str(latin), "--out", out], str(latin), "not UTF-8")

    empty = tmp_path / "empty.gpkg"
    pyogrio.raw.write(
        empty,
        np.array([], dtype=object),
        field_data=[np.array([], dtype=object)],
        fields=["name"],
        crs="EPSG:4326",
        geometry_type="Polygon",
    )
    _bad(capsys, [str(empty), "--out", out], str(empty), "no Polygon or MultiPolygon")

    bytes_1252 = tmp_path / "field.geojson"
    bytes_1252.write_bytes(
        json.dumps(
            {
                "type": "Feature",
                "properties": {"name": "X"},
                "geometry": shapely.geometry.mapping(shapes.polygon(OUTER)),
            }
        )
        .replace('"X"', '"Gr\\u00f6\\u00dfe"')
        .encode()
        .replace(b"\\u00f6\\u00df", "öß".encode("cp1252"))
    )
    _bad(capsys, [str(bytes_1252), "--out", out], str(bytes_1252), "not UTF-8")

    bad_xml = tmp_path / "TASKDATA.XML"
    bad_xml.write_text("<ISO11783_TaskData><PFD C='x'><PLN A='1'><LSG A='1'><PNT C='45' D='oops'/>")
    _bad(capsys, [str(bad_xml), "--out", out], str(bad_xml), "not valid XML")
    assert not (tmp_path / "out").exists()


def test_a_field_file_reads_the_same_through_every_format(tmp_path, shapes):
    """One polygon with a hole through GeoJSON, GeoPackage, KML, Shapefile (UTM) and ISOXML: the same
    field."""
    source = shapes.polygon(OUTER, [POND])
    one = {"Only": (OUTER, [POND])}
    paths = [_write_shapefile(tmp_path / "s", [source], "EPSG:32632")]
    for suffix, driver in ((".gpkg", "GPKG"), (".geojson", "GeoJSON"), (".kml", "KML")):
        path = tmp_path / f"one{suffix}"
        pyogrio.raw.write(
            path,
            shapely.to_wkb(np.array([source], dtype=object)),
            field_data=[np.array(list(one), dtype=object)],
            fields=["name"],
            crs="EPSG:4326",
            geometry_type="Polygon",
            driver=driver,
        )
        paths.append(path)
    xml = tmp_path / "TASKDATA.XML"
    xml.write_bytes(_taskdata({"Only": source}))
    paths.append(xml)
    for path in paths:
        (record,) = read_fields(path)
        assert isinstance(record.geometry, Polygon) and len(record.geometry.interiors) == 1, path
        plan = _plan_file(path)
        assert _hausdorff_m(plan, source) < TOLERANCE_M, path


def test_an_attribute_value_shared_by_two_fields_is_ambiguous(tmp_path, shapes):
    polys = [shapes.polygon(FIELDS["Back forty"][0]), shapes.polygon(FIELDS["Long acre"][0])]
    shp = _write_shapefile(tmp_path / "crops", polys, "EPSG:32632", names=["A", "B"])
    with pytest.raises(PlanningError, match="2 fields match 'wheat': 'A', 'B'"):
        _plan_file(shp, "wheat")
