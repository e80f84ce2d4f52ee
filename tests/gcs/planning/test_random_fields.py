"""Seeded random concave fields with holes or no-fly zones: the planner's invariants hold on shapes
nobody drew by hand."""

import dataclasses

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from gcs.planning import default_scenario, plan_survey
from gcs.planning.lanes import outline
from gcs.planning.planner import turn_radius_m
from mavwire.dialect import mav

R = turn_radius_m(13.5, 0.0, 30.0)


def _star(rng):
    k = int(rng.integers(5, 11))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    r = rng.uniform(90, 240, k)
    return list(zip(r * np.cos(ang), r * np.sin(ang), strict=True))


def _min_radius(p):
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 1e-6])
    p = p[keep]
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T)
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    bent = cross > 1e-6 * ab * bc
    return float((ab[bent] * bc[bent] * ca[bent] / (2 * cross[bent])).min())


def _square(centre, half):
    return [
        (centre.x - half, centre.y - half),
        (centre.x + half, centre.y - half),
        (centre.x + half, centre.y + half),
        (centre.x - half, centre.y + half),
    ]


@pytest.mark.parametrize("seed", range(8))
def test_invariants_on_random_fields(seed, shapes):
    """Odd seeds: a hole (overflown, crop around it covered); seeds 2 and 6: a no-fly zone."""
    rng = np.random.default_rng(seed)
    ring = _star(rng)
    holes, zones = [], ()
    outer = Polygon(ring)
    square = _square(outer.representative_point(), 15)
    inside = outer.buffer(-5).contains(Polygon(square))
    if seed % 2 and inside:
        holes = [square]
    scenario = default_scenario()
    if seed % 4 == 2 and inside:
        zones = (shapes.polygon(square),)
        scenario = dataclasses.replace(scenario, no_fly=zones)
    plan = plan_survey(scenario, shapes.polygon(ring, holes))
    field = plan.field.polygon
    spacing = plan.lane_spacing_m
    # lanes stay in (or, over oblique ends, within half a lane of) the field's outline and never
    # bridge a gap outside it; they run straight over holes
    whole = outline(field)
    for lane in plan.lanes:
        seg = LineString([lane.start, lane.end])
        assert whole.buffer(spacing / 2 + 1e-6).contains(seg)
        assert len(getattr(seg.intersection(whole.buffer(1e-6)), "geoms", [None])) == 1
    assert _min_radius(plan.path) >= R * (1 - 1e-6)
    assert plan.summary["coverage_pct"] >= (80.0 if zones else 95.0)
    if zones:
        assert plan.no_fly is not None and not LineString(plan.path).intersects(plan.no_fly)
        assert plan.summary["no_fly"]["coverage_cost_pct"] > 0.0
    trig = [m.param1 for m in plan.items if m.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert trig == [plan.coverage.trigger_distance_m, 0.0] * len(plan.lanes)
