"""Concave fields, holes, lane angles: lanes stay in the field and fly straight over holes."""

import dataclasses
import math

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import LineString, Polygon

from gcs.planning import default_scenario, plan_survey
from gcs.planning.fields import project


def _enu(plan, ring, shapes):
    lonlat = shapes.polygon(ring).exterior.coords
    e, n = plan.field.to_enu([p[1] for p in lonlat], [p[0] for p in lonlat])
    return Polygon(np.column_stack([e, n]))


@pytest.fixture(scope="module")
def scenario():
    return default_scenario()


@pytest.mark.parametrize("angle", [90.0, 0.0, None])
def test_no_lane_crosses_the_notch_of_a_u_shaped_field(scenario, angle, shapes):
    plan = plan_survey(dataclasses.replace(scenario, angle_deg=angle), shapes.polygon(shapes.U_RING))
    notch = _enu(plan, shapes.NOTCH_RING, shapes).buffer(-0.01)
    assert plan.lanes
    for lane in plan.lanes:
        assert not LineString([lane.start, lane.end]).intersects(notch)
    # the band of field below the notch's floor gets its own short lane
    assert plan.summary["coverage_pct"] >= 99.99


def test_lanes_run_straight_over_a_hole(scenario, shapes):
    field = shapes.polygon(shapes.HOLE_OUTER, [shapes.HOLE_RING])
    plan = plan_survey(dataclasses.replace(scenario, angle_deg=90.0), field)
    hole = _enu(plan, shapes.HOLE_RING, shapes)
    assert plan.summary["field"]["holes"] == 1 and not plan.warnings
    # one piece per strip: no lane stops at the hole, the ones in line with it fly across it
    assert len({lane.strip for lane in plan.lanes}) == len(plan.lanes)
    assert any(LineString([lane.start, lane.end]).crosses(hole) for lane in plan.lanes)
    assert plan.summary["coverage_pct"] == pytest.approx(100.0, abs=1e-6)


def test_auto_angle_follows_a_rotated_rectangle(scenario, shapes):
    rect = Polygon([(-100, -75), (100, -75), (100, 75), (-100, 75)])
    for turn in (30.0, -50.0):
        ring = list(affinity.rotate(rect, turn, origin=(0, 0)).exterior.coords)[:-1]
        plan = plan_survey(scenario, shapes.polygon(ring))
        # lanes along the long side: bearing 90 deg rotated counter-clockwise by `turn`
        expected = (90.0 - turn) % 180.0
        diff = abs(plan.angle_deg - expected) % 180.0
        assert min(diff, 180.0 - diff) < 0.5
        assert plan.summary["coverage_pct"] == pytest.approx(100.0, abs=1e-6)


def test_given_angle_is_honoured(scenario):
    plan = plan_survey(dataclasses.replace(scenario, angle_deg=30.0))
    for lane in plan.lanes:
        bearing = math.degrees(math.atan2(lane.end[0] - lane.start[0], lane.end[1] - lane.start[1])) % 180.0
        assert bearing == pytest.approx(30.0, abs=1e-6)
    assert plan.summary["coverage_pct"] == pytest.approx(100.0, abs=1e-3)


def test_auto_angle_is_no_slower_than_either_axis(scenario):
    auto = plan_survey(scenario).summary["estimated_time_s"]["total"]
    for angle in (0.0, 90.0, 45.0):
        fixed = plan_survey(dataclasses.replace(scenario, angle_deg=angle)).summary["estimated_time_s"][
            "total"
        ]
        assert auto <= fixed + 1e-6


def test_entry_corner_is_honoured(scenario):
    for corner, sign in (("ne", (1, 1)), ("sw", (-1, -1)), ("nw", (-1, 1))):
        plan = plan_survey(dataclasses.replace(scenario, entry=corner, angle_deg=90.0))
        first = plan.lanes[0].start
        assert np.sign(first[0]) == sign[0] and np.sign(first[1]) == sign[1]


def test_lanes_in_a_trapezoid_cover_its_oblique_ends(scenario, shapes):
    ring = [(0, 0), (300, 0), (240, 150), (40, 150)]
    plan = plan_survey(dataclasses.replace(scenario, angle_deg=90.0), shapes.polygon(ring))
    assert plan.summary["coverage_pct"] == pytest.approx(100.0, abs=1e-6)


def test_polygon_projection_round_trips(shapes):
    fld, warnings = project(shapes.polygon(shapes.U_RING), 130.0)
    assert not warnings and fld.polygon.area == pytest.approx(200 * 150 - 80 * 90, rel=1e-6)
    lonlat = fld.geodetic()
    assert lonlat.symmetric_difference(shapes.polygon(shapes.U_RING)).area < 1e-14
