"""`cropwing plan --fence`: a geofence around the field and the flown path plus the turn margin, the
file formats MAVProxy uses, and the vehicle's own fence check accepting what the planner writes."""

import dataclasses
import json

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from autopilot.fence import parse_fence
from gcs.fence_files import FenceFileError, read_fence, read_rally, write_points, write_wpl
from gcs.planning import PlanningError, default_scenario, plan_survey
from gcs.planning.cli import main
from gcs.planning.fence import RTL_LOITER_RADIUS_M, fence_items, fence_polygons
from mavwire.dialect import mav

OUTER = [(0, 0), (300, 0), (300, 200), (0, 200)]
ZONE = [(120, 70), (180, 70), (180, 130), (120, 130)]


def _inclusion_enu(plan, items) -> Polygon:
    vertices = [
        (i.lat_deg, i.lon_deg) for i in items if i.command == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    ]
    e, n = plan.field.to_enu([v[0] for v in vertices], [v[1] for v in vertices])
    return Polygon(np.column_stack([e, n]))


def test_default_plan_fence_holds_the_field_path_and_home_with_the_turn_margin():
    plan = plan_survey(default_scenario())
    items = fence_items(plan)
    result, reason, zones = parse_fence(items)
    assert result == mav.MAV_MISSION_ACCEPTED, reason
    assert len(zones.inclusion_polygons) == 1 and zones.return_point == pytest.approx(plan.home[:2], abs=1e-7)
    fence = _inclusion_enu(plan, items)
    margin = plan.turn_radius_m
    assert fence.exterior.distance(LineString(plan.path)) >= margin - 0.01
    assert fence.contains(LineString(plan.path)) and fence.contains(plan.field.polygon)
    home = Point(*(float(v) for v in plan.field.to_enu(plan.home[0], plan.home[1])))
    assert fence.contains(home.buffer(RTL_LOITER_RADIUS_M + margin - 0.01))
    # not absurdly large: within the margin and the simplification of the hull
    hull = plan.field.polygon.union(LineString(plan.path)).union(home.buffer(RTL_LOITER_RADIUS_M)).convex_hull
    assert fence.area <= hull.buffer(margin + 5.0).area


def test_margin_option_and_bad_margins():
    plan = plan_survey(default_scenario())
    wide, _ = fence_polygons(plan, 100.0)
    narrow, _ = fence_polygons(plan, 0.0)
    assert wide.contains(narrow) and wide.area > narrow.area
    for bad in (-1.0, float("nan")):
        with pytest.raises(PlanningError, match="--fence-margin"):
            fence_polygons(plan, bad)


def test_a_no_fly_zone_is_an_exclusion_polygon(shapes):
    scenario = dataclasses.replace(default_scenario(), angle_deg=90.0, no_fly=(shapes.polygon(ZONE),))
    plan = plan_survey(scenario, shapes.polygon(OUTER))
    items = fence_items(plan)
    result, reason, zones = parse_fence(items)
    assert result == mav.MAV_MISSION_ACCEPTED, reason
    assert len(zones.exclusion_polygons) == 1
    excl = [
        (i.lat_deg, i.lon_deg) for i in items if i.command == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    ]
    e, n = plan.field.to_enu([v[0] for v in excl], [v[1] for v in excl])
    zone = Polygon(np.column_stack([e, n]))
    assert not LineString(plan.path).intersects(zone)
    assert zone.area == pytest.approx(plan.no_fly.area, rel=0.02)


def test_cli_writes_the_fence_beside_the_plan(tmp_path, capsys):
    assert main(["--fence", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    path = tmp_path / "olcenengo.fence"
    assert str(path) in summary["files"]
    items = read_fence(path.read_text())
    assert parse_fence(items)[0] == mav.MAV_MISSION_ACCEPTED
    # the .plan's geoFence holds the same polygon (QGroundControl and MAVSDK's import read it)
    fence = json.loads((tmp_path / "olcenengo.plan").read_text())["geoFence"]
    assert [p["inclusion"] for p in fence["polygons"]] == [True]
    vertices = [(i.x, i.y) for i in items if i.command == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION]
    assert [(round(a * 1e7), round(o * 1e7)) for a, o in fence["polygons"][0]["polygon"]] == vertices
    # without --fence the .plan has none
    assert main(["--out", str(tmp_path / "plain")]) == 0
    assert json.loads((tmp_path / "plain" / "olcenengo.plan").read_text())["geoFence"]["polygons"] == []
    assert not (tmp_path / "plain" / "olcenengo.fence").exists()
    assert main(["--fence-margin", "10", "--out", str(tmp_path)]) == 2
    assert "--fence-margin needs --fence" in capsys.readouterr().err


def test_fence_and_rally_files_round_trip_and_bad_lines_are_named():
    plan = plan_survey(default_scenario())
    items = fence_items(plan)
    again = read_fence(write_wpl(items))
    assert [(i.command, i.x, i.y, i.param1) for i in again] == [
        (i.command, i.x, i.y, i.param1) for i in items
    ]
    vertices = [(45.0, 8.0), (45.001, 8.0), (45.001, 8.001)]
    points = read_fence(write_points((45.0005, 8.0005), vertices))
    assert [i.command for i in points] == [5000, 5001, 5001, 5001]
    assert [i.param1 for i in points[1:]] == [3.0] * 3
    rally = read_rally("RALLY 45.0 8.0 80 40 0 0\nRALLY 45.001 8.001 90 40 0 0\n")
    assert [(i.command, i.z, i.frame) for i in rally] == [(5100, 80.0, 3), (5100, 90.0, 3)]
    with pytest.raises(FenceFileError, match="line 2"):
        read_fence("45.0 8.0\n45.0 x\n45.1 8.0\n45.1 8.1\n45.0 8.0\n")
    with pytest.raises(FenceFileError, match="repeat the first vertex"):
        read_fence("45.0 8.0\n45.0 8.0\n45.1 8.0\n45.1 8.1\n45.2 8.2\n")
    with pytest.raises(FenceFileError, match="line 1"):
        read_rally("RALLY 45.0 8.0\n")
    with pytest.raises(FenceFileError, match="not a fence item"):
        read_fence("QGC WPL 110\n0\t0\t3\t16\t0\t0\t0\t0\t45.0\t8.0\t100\t1\n")
