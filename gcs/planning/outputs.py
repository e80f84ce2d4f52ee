"""Turn a :class:`SurveyPlan` into file contents: QGC .plan with a survey ComplexItem, .waypoints, GeoJSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, mapping

from gcs.planning import formats
from gcs.planning import items as it
from gcs.planning.camera import Camera
from gcs.planning.lanes import swath
from gcs.planning.planner import SurveyPlan
from mavwire.dialect import mav


def _camera_calc(plan: SurveyPlan) -> dict:
    s, cov = plan.scenario, plan.coverage
    calc = {
        "version": 2,
        "DistanceMode": 1,
        "DistanceToSurface": round(cov.altitude_m, 3),
        "AdjustedFootprintSide": round(cov.lane_spacing_m, 4),
        "AdjustedFootprintFrontal": round(cov.trigger_distance_m, 4),
    }
    if not isinstance(s.sensor, Camera):
        return {"CameraName": "Manual (no camera specs)", **calc}
    cam = s.sensor
    return {
        "CameraName": "Custom Camera",
        **calc,
        "ValueSetIsDistance": s.gsd_cm is None,
        "ImageDensity": round(cov.gsd_cm[0], 4),
        "FrontalOverlap": s.front_overlap_pct,
        "SideOverlap": s.side_overlap_pct,
        "SensorWidth": cam.sensor_width_mm,
        "SensorHeight": cam.sensor_height_mm,
        "ImageWidth": cam.image_width_px,
        "ImageHeight": cam.image_height_px,
        "FocalLength": cam.focal_length_mm,
        "Landscape": cam.landscape,
        "FixedOrientation": False,
        "MinTriggerInterval": s.min_trigger_interval_s,
    }


def _survey_span(mission: list[it.MissionItem]) -> tuple[int, int]:
    """First and last seq of the survey proper: the first trigger's lead-in waypoint to the last run-out."""
    triggers = [m.seq for m in mission if m.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    first_on = triggers[0]
    # lead-in waypoint, then lane-start waypoint, then the trigger
    first = first_on - 2
    last = triggers[-1] + 1
    return first, last


def plan_json(plan: SurveyPlan) -> dict:
    """The QGC plan document for a survey."""
    first, last = _survey_span(plan.items)
    poly = plan.field.geodetic()
    outer = max(getattr(poly, "geoms", [poly]), key=lambda p: p.area)
    ring = [[round(lat, 9), round(lon, 9)] for lon, lat in list(outer.exterior.coords)[:-1]]
    # QGC draws the survey from these: the survey's own waypoints, lanes and turn arcs
    visual = [
        [round(m.lat_deg, 7), round(m.lon_deg, 7)]
        for m in plan.items[first : last + 1]
        if m.command == mav.MAV_CMD_NAV_WAYPOINT
    ]
    s = plan.scenario
    survey = {
        "first": first,
        "last": last,
        "type": "ComplexItem",
        "complexItemType": "survey",
        "version": 5,
        "angle": round(plan.angle_deg, 6),
        "entryLocation": 0,
        "flyAlternateTransects": False,
        "splitConcavePolygons": False,
        "polygon": ring,
        "transect": {
            "version": 2,
            "TurnAroundDistance": s.band_m,
            "CameraTriggerInTurnAround": False,
            "HoverAndCapture": False,
            "Refly90Degrees": False,
            "CameraShots": plan.summary["photos"],
            "VisualTransectPoints": visual,
            "CameraCalc": _camera_calc(plan),
        },
    }
    return formats.plan_document(plan.items, plan.home, s.airspeed_mps, survey)


def geojson(plan: SurveyPlan) -> dict:
    """Field, flown lanes, path and sensor footprints as a GeoJSON FeatureCollection (lon, lat)."""
    fld = plan.field

    def to_ll(geom):
        def back(c):
            lat, lon = fld.to_geodetic(c[:, 0], c[:, 1])
            return np.column_stack([np.round(lon, 9), np.round(lat, 9)])

        return mapping(shapely.transform(geom, back))

    feats = [
        {
            "type": "Feature",
            "properties": {"kind": "field", **plan.summary["field"]},
            "geometry": to_ll(fld.polygon),
        }
    ]
    for i, lane in enumerate(plan.lanes):
        feats.append(
            {
                "type": "Feature",
                "properties": {
                    "kind": "lane",
                    "order": i,
                    "strip": lane.strip,
                    "length_m": round(lane.length_m, 2),
                },
                "geometry": to_ll(LineString([lane.start, lane.end])),
            }
        )
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": "footprint", "order": i},
                "geometry": to_ll(swath(lane, plan.coverage.footprint_side_m)),
            }
        )
    feats.append(
        {
            "type": "Feature",
            "properties": {"kind": "path", **plan.summary["path_length_m"]},
            "geometry": to_ll(LineString(plan.path)),
        }
    )
    return {"type": "FeatureCollection", "features": feats}


def output_files(plan: SurveyPlan, out_dir: Path, stem: str) -> dict[Path, str]:
    """{path: text} of the three output files."""
    return {
        out_dir / f"{stem}.plan": json.dumps(plan_json(plan), indent=1, allow_nan=False) + "\n",
        out_dir / f"{stem}.waypoints": formats.waypoints_text(plan.items, plan.home),
        out_dir / f"{stem}.geojson": json.dumps(geojson(plan), indent=1) + "\n",
    }
