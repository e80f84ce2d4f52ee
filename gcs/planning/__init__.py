"""Survey planning: a field polygon and a camera/GSD become a fixed-wing snake mission.

Python API (what ``cropwing plan`` and ``cropwing fly`` use)::

    from gcs.planning import load_scenario, default_scenario, plan_survey, read_mission

    scenario = default_scenario()                 # missions/olcenengo.toml, the paper's field
    plan = plan_survey(scenario)                  # -> SurveyPlan
    plan.items        # list[MissionItem]: MISSION_ITEM_INT fields (seq, frame, command, current,
                      #   autocontinue, param1..4, x = lat*1e7, y = lon*1e7, z = m above home);
                      #   seq 0 first, no home item; NAV_WAYPOINT frame 3, DO_SET_CAM_TRIGG_DIST,
                      #   DO_CHANGE_SPEED, optional NAV_TAKEOFF, final RTL (or NAV_LOITER_UNLIM)
    plan.field        # Field: .polygon (shapely, local ENU metres, holes = ground without crop),
                      #   .origin (lat_deg, lon_deg, alt_m AMSL), .to_geodetic(), .to_enu()
    plan.lanes        # flown lane pieces in order, each oriented as flown (ENU start/end, m)
    plan.path         # (N, 2) ENU metres: the flown path incl. turn arcs, from the start state
    plan.home         # (lat_deg, lon_deg, alt_m AMSL), default the field's south-west corner
    plan.footprint_m, plan.lane_spacing_m, plan.coverage (trigger distance, GSD), plan.turn_radius_m
    plan.summary      # the dict `cropwing plan --json` prints; with no-fly zones also "no_fly" (zones,
                      #   crop inside them, coverage without them and what they cost, %), with a field
                      #   in several parts "parts" (lanes, bearing, area of each, in flown order)

    load_scenario(path) -> Scenario; dataclasses.replace(scenario, altitude_m=..., angle_deg=...)
    dataclasses.replace(scenario, wind=WindForecast(north, east))  # plan for a wind forecast (m/s NED,
        #   margins 2 m/s / 30 deg); plan.summary["wind"] says what it assumed and made of it
    read_fields(path) -> [FieldRecord(name, geometry, attributes, no_fly)], all (lon, lat), from
        .shp/.gpkg/.geojson/.kml (pyogrio, any CRS), ISOXML TASKDATA.XML/.zip, .wkt, .plan
    select(records, path, name) -> the one field named so; read_field(path, name) its geometry
    plan.no_fly       # ENU no-fly zones (scenario [[no_fly]] + the file's obstacles) or None
    read_mission(path) -> MissionFile(items, home, polygons)  for .plan and .waypoints
    read_plan, read_waypoints, waypoints_text, plan_document   (gcs.planning.formats)
    output_files(plan, out_dir, stem) -> {path: text}, formats.write_files(...) writes all or nothing

Bad input raises :class:`PlanningError` (a ValueError) with a one-line message naming the value.

Frames and units: local ENU metres at the field centroid (pymap3d tangent plane), headings
counter-clockwise from east inside; lane angles are compass bearings in degrees (0 = north-south
lanes, 90 = east-west) at the edges; altitudes in metres above home (MAVLink frame 3).
"""

from gcs.planning.errors import PlanningError
from gcs.planning.field_files import FieldRecord, read_field, read_fields, select
from gcs.planning.fields import Field
from gcs.planning.formats import MissionFile, read_mission, read_plan, read_waypoints
from gcs.planning.items import MissionItem
from gcs.planning.outputs import output_files
from gcs.planning.planner import SurveyPlan, plan_survey, turn_radius_m
from gcs.planning.scenario import Scenario, default_scenario, load_scenario, missions_dir
from gcs.planning.wind import WindForecast

__all__ = [
    "Field",
    "FieldRecord",
    "MissionFile",
    "MissionItem",
    "PlanningError",
    "Scenario",
    "SurveyPlan",
    "default_scenario",
    "load_scenario",
    "missions_dir",
    "output_files",
    "plan_survey",
    "read_field",
    "read_fields",
    "read_mission",
    "read_plan",
    "read_waypoints",
    "select",
    "turn_radius_m",
    "WindForecast",
]
