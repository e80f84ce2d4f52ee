"""Field formats (GeoJSON with holes, KML, WKT, QGC .plan survey polygon), scenario options, items."""

import dataclasses
import json

import pytest

from gcs.planning import PlanningError, default_scenario, load_scenario, plan_survey, read_field
from gcs.planning.fields import project
from mavwire.dialect import mav


def _ring_text(poly, sep=","):
    return " ".join(f"{x:.9f}{sep}{y:.9f}" for x, y in poly.exterior.coords)


def test_formats_read_the_same_field(tmp_path, shapes, write_geojson):
    poly = shapes.polygon(shapes.HOLE_OUTER, [shapes.HOLE_RING])
    hole = poly.interiors[0]
    kml = tmp_path / "f.kml"
    kml.write_text(
        '<?xml version="1.0"?><kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon>'
        f"<outerBoundaryIs><LinearRing><coordinates>{_ring_text(poly)}</coordinates></LinearRing>"
        "</outerBoundaryIs><innerBoundaryIs><LinearRing><coordinates>"
        + " ".join(f"{x:.9f},{y:.9f},0" for x, y in hole.coords)
        + "</coordinates></LinearRing></innerBoundaryIs></Polygon></Placemark></kml>"
    )
    wkt = tmp_path / "f.wkt"
    wkt.write_text("SRID=4326;" + poly.wkt)
    plan = tmp_path / "f.plan"
    plan.write_text(
        json.dumps(
            {
                "fileType": "Plan",
                "version": 1,
                "mission": {
                    "version": 2,
                    "items": [
                        {
                            "type": "ComplexItem",
                            "complexItemType": "survey",
                            "polygon": [[y, x] for x, y in list(poly.exterior.coords)[:-1]],
                        }
                    ],
                },
            }
        )
    )
    geo = read_field(write_geojson(poly))
    for path in (kml, wkt):
        assert read_field(path).symmetric_difference(geo).area < 1e-11  # 9 decimals in the file
    # a QGC survey polygon has no holes
    assert read_field(plan).symmetric_difference(shapes.polygon(shapes.HOLE_OUTER)).area < 1e-15


def test_wkt_in_another_crs_is_refused(tmp_path, shapes):
    wkt = tmp_path / "f.wkt"
    wkt.write_text("SRID=32632;" + shapes.polygon(shapes.HOLE_OUTER).wkt)
    with pytest.raises(PlanningError, match="unknown CRS 'SRID=32632'"):
        read_field(wkt)


def test_unknown_field_suffix(tmp_path):
    path = tmp_path / "f.dxf"
    path.write_text("x")
    with pytest.raises(PlanningError, match="unknown format '.dxf'"):
        read_field(path)


def test_near_duplicate_vertices_are_dropped(shapes):
    ring = [(0, 0), (200, 0), (200.2, 0.1), (200, 150), (0, 150)]
    fld, _ = project(shapes.polygon(ring), 130.0)
    assert len(fld.polygon.exterior.coords) == 5


def test_takeoff_and_loiter_options():
    plan = plan_survey(dataclasses.replace(default_scenario(), takeoff=True, end="loiter"))
    first, last = plan.items[0], plan.items[-1]
    assert first.command == mav.MAV_CMD_NAV_TAKEOFF and first.current == 1 and first.z == 100.0
    assert (first.lat_deg, first.lon_deg) == pytest.approx(plan.home[:2], abs=1e-7)
    assert last.command == mav.MAV_CMD_NAV_LOITER_UNLIM and last.param3 >= plan.turn_radius_m
    assert last.frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT


def test_wind_widens_turns_and_flags_the_trigger(tmp_path):
    calm = plan_survey(default_scenario())
    windy = plan_survey(dataclasses.replace(default_scenario(), max_wind_mps=5.0))
    assert windy.turn_radius_m == pytest.approx(60.45, abs=0.01)
    assert windy.summary["path_length_m"]["survey"] > calm.summary["path_length_m"]["survey"]
    assert windy.summary["trigger"]["interval_at_max_wind_s"] == pytest.approx(20.0 / 18.5, abs=1e-3)


def test_scenario_file_errors(tmp_path):
    bad = tmp_path / "s.toml"
    sensor = "[sensor]\nside_m = 20\nfront_m = 20\nreference_altitude_m = 100\n"
    bad.write_text('[flight]\nentry = "middle"\n' + sensor)
    with pytest.raises(PlanningError, match="entry 'middle' is not one of"):
        load_scenario(bad)
    bad.write_text("[flght]\n")
    with pytest.raises(PlanningError, match="unknown scenario table 'flght'"):
        load_scenario(bad)
    bad.write_text('[sensor]\nkind = "camera"\nsensor_width_mm = 4.8\n')
    with pytest.raises(PlanningError, match="lacks 'sensor_height_mm'"):
        load_scenario(bad)
