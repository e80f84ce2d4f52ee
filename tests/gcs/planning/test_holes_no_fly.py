"""Holes are overflown and the crop around them covered; no-fly zones are never entered, lanes and turns
alike, and what they cost in coverage is reported."""

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon, box

from gcs.planning import PlanningError, default_scenario, dubins, missions_dir, plan_survey
from gcs.planning.cli import main

OUTER = [(0, 0), (300, 0), (300, 200), (0, 200)]
HOLES = {
    "one": [[(120, 70), (180, 70), (180, 130), (120, 130)]],
    "several": [
        [(30, 30), (80, 30), (80, 60), (30, 60)],
        [(120, 70), (180, 70), (180, 130), (120, 130)],
        [(220, 140), (260, 140), (240, 175)],
    ],
    # 4 m of crop between the hole and the field's west edge
    "near an edge": [[(4, 80), (45, 80), (45, 125), (4, 125)]],
}


def _enu(plan, ring, shapes):
    lonlat = shapes.polygon(ring).exterior.coords
    e, n = plan.field.to_enu([p[1] for p in lonlat], [p[0] for p in lonlat])
    return Polygon(np.column_stack([e, n]))


def _footprints(plan):
    """The sensor's ground strips along the flown lanes, built here from the lanes and the footprint."""
    across = plan.footprint_m[0]
    out = []
    for lane in plan.lanes:
        (x0, y0), (x1, y1) = lane.start, lane.end
        rect = box(0.0, -across / 2, math.hypot(x1 - x0, y1 - y0), across / 2)
        rect = affinity.rotate(rect, math.atan2(y1 - y0, x1 - x0), origin=(0, 0), use_radians=True)
        out.append(affinity.translate(rect, x0, y0))
    return shapely.union_all(out)


@pytest.mark.parametrize("case", list(HOLES))
@pytest.mark.parametrize("angle", [90.0, 0.0, None])
def test_crop_around_holes_is_covered(case, angle, shapes):
    field = shapes.polygon(OUTER, HOLES[case])
    plan = plan_survey(dataclasses.replace(default_scenario(), angle_deg=angle), field)
    crop = plan.field.polygon
    assert len(crop.interiors) == len(HOLES[case])
    covered = _footprints(plan).intersection(crop).area / crop.area
    assert covered >= 0.99
    assert plan.summary["coverage_pct"] == pytest.approx(100.0 * covered, abs=1e-3)
    assert "no_fly" not in plan.summary and not plan.warnings


def _densified(plan, step_m=0.5):
    """The flown path rebuilt independently from the mission's own states: every turn as a Dubins path
    sampled every ``step_m`` (arcs included), every lane as its straight line."""
    pts = [np.asarray(plan.path[0])]
    state = (*plan.path[0], math.pi / 2)
    band = plan.scenario.band_m
    for lane in plan.lanes:
        a, b = np.asarray(lane.start), np.asarray(lane.end)
        u = (b - a) / np.linalg.norm(b - a)
        h = math.atan2(u[1], u[0])
        entry = (*(a - band * u), h)
        turn = dubins.shortest(state, entry, plan.turn_radius_m)
        pts.append(turn.sample(step_m)[:, :2])
        pts.append(np.array([a, b, b + band * u]))
        state = (*(b + band * u), h)
    return LineString(np.vstack(pts))


ZONE_INSIDE = [(120, 70), (180, 70), (180, 130), (120, 130)]
ZONE_AT_EDGE = [(260, 60), (320, 60), (320, 110), (260, 110)]  # half outside the east edge


@pytest.mark.parametrize("zone_ring", [ZONE_INSIDE, ZONE_AT_EDGE], ids=["inside", "at the edge"])
@pytest.mark.parametrize("angle", [90.0, 0.0, None])
def test_no_fly_zone_is_never_entered(zone_ring, angle, shapes):
    scenario = dataclasses.replace(default_scenario(), angle_deg=angle, no_fly=(shapes.polygon(zone_ring),))
    plan = plan_survey(scenario, shapes.polygon(OUTER))
    zone = _enu(plan, zone_ring, shapes)
    path = _densified(plan)
    # the rebuilt path is the planner's (same turns), so checking it checks the plan
    assert path.length == pytest.approx(LineString(plan.path).length, rel=1e-3)
    assert not path.intersects(zone)
    assert path.distance(zone) >= scenario.no_fly_margin_m - 1e-6
    for lane in plan.lanes:
        assert not LineString([lane.start, lane.end]).intersects(zone)
    # the chords between the mission's own waypoints (arc points every 30 deg) stay out too
    wps = [(m.lat_deg, m.lon_deg) for m in plan.items if m.command == 16]
    e, n = plan.field.to_enu([w[0] for w in wps], [w[1] for w in wps])
    assert not LineString(np.column_stack([e, n])).intersects(zone)
    # what the zone costs: the crop inside it and the coverage lost against lanes without it
    cost = plan.summary["no_fly"]
    crop = plan.field.polygon
    assert cost["zones"] == 1
    assert cost["crop_inside_m2"] == pytest.approx(crop.intersection(zone).area, rel=1e-3)
    assert cost["coverage_without_zones_pct"] == pytest.approx(100.0, abs=1e-3)
    covered = _footprints(plan).intersection(crop).area / crop.area
    assert plan.summary["coverage_pct"] == pytest.approx(100.0 * covered, abs=1e-3)
    assert cost["coverage_cost_pct"] == pytest.approx(100.0 - 100.0 * covered, abs=1e-3)
    # the zone's own crop is lost at least
    assert cost["coverage_cost_pct"] >= 100.0 * cost["crop_inside_m2"] / crop.area - 1e-6


def test_a_hole_and_a_no_fly_zone_are_told_apart(shapes):
    """The same square as a hole costs nothing; as a no-fly zone it costs coverage and bends the path."""
    ring = ZONE_INSIDE
    as_hole = plan_survey(
        dataclasses.replace(default_scenario(), angle_deg=90.0), shapes.polygon(OUTER, [ring])
    )
    as_zone = plan_survey(
        dataclasses.replace(default_scenario(), angle_deg=90.0, no_fly=(shapes.polygon(ring),)),
        shapes.polygon(OUTER),
    )
    square = _enu(as_hole, ring, shapes)
    assert LineString(as_hole.path).intersects(square)
    assert not LineString(as_zone.path).intersects(square)
    assert as_hole.summary["coverage_pct"] == pytest.approx(100.0, abs=1e-6)
    assert as_zone.summary["coverage_pct"] < 95.0


def test_no_fly_tables_in_a_scenario_reach_the_json_summary(tmp_path, shapes, write_geojson, capsys):
    field = write_geojson(shapes.polygon(OUTER))
    zone = [[lat, lon] for lon, lat in shapes.polygon(ZONE_INSIDE).exterior.coords]
    toml = tmp_path / "s.toml"
    text = (missions_dir() / "olcenengo.toml").read_text()
    assert 'path = "olcenengo.geojson"' in text
    toml.write_text(
        text.replace('path = "olcenengo.geojson"', f'path = "{field}"')
        + '\n[[no_fly]]\nname = "pylon"\npoints = '
        + json.dumps(zone)
        + "\n"
    )
    assert main(["--scenario", str(toml), "--out", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["no_fly"]["zones"] == 1 and summary["no_fly"]["coverage_cost_pct"] > 0


@pytest.mark.parametrize(
    "points, message",
    [
        ([[45.0, 8.0], [45.1, 8.0]], "at least 3 points"),
        ([[45.0, 8.0], [45.1, 8.0], [95.0, 8.1]], "outside lat"),
        ([[45.0, 8.0], [45.1, 8.0], "x"], "is not [lat, lon]"),
    ],
)
def test_bad_no_fly_tables_are_refused(tmp_path, points, message):
    from gcs.planning.scenario import scenario_from_dict

    data = {
        "sensor": {"side_m": 20, "front_m": 20, "reference_altitude_m": 100},
        "no_fly": [{"points": points}],
    }
    with pytest.raises(PlanningError, match=message.replace("[", r"\[")):
        scenario_from_dict(data, tmp_path)


def test_a_zone_that_leaves_no_safe_order_is_refused(shapes):
    """A zone ringing the field with home outside it: no transit in avoids it, so no plan is made."""
    ring = shapes.polygon(
        [(-200, -200), (500, -200), (500, 400), (-200, 400)],
        [[(-40, -40), (340, -40), (340, 240), (-40, 240)]],
    )
    (home,) = shapes.polygon([(-300, -300), (-290, -300), (-300, -290)]).exterior.coords[:1]
    scenario = dataclasses.replace(default_scenario(), no_fly=(ring,), home=(home[1], home[0], 130.0))
    with pytest.raises(PlanningError, match="out of the no-fly zones"):
        plan_survey(scenario, shapes.polygon(OUTER))
