"""Where a flight's mission and survey come from: a field (planned here with the survey planner) or
a ready .plan / .waypoints file. Shared by `cropwing fly`, `compare` and `campaign`.

With a mission file, coverage uses the file's survey polygon (a .plan has one) and the sensor of the
scenario (``--scenario``, by default the paper's). A field is planned for a wind forecast when one is
given (``cropwing fly`` gives the wind it flies in, or ``--plan-wind``), else for the scenario's own
``[wind]``; a mission file is flown as it was planned.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pymap3d

from gcs.planning.camera import Camera
from gcs.planning.errors import PlanningError
from gcs.planning.field_files import read_fields, select
from gcs.planning.formats import is_waypoints_file, read_mission, write_files
from gcs.planning.outputs import output_files
from gcs.planning.planner import plan_survey
from gcs.planning.scenario import default_scenario, load_scenario, with_forecast
from gcs.report.coverage import FieldOfView
from gcs.report.metrics import Survey

#: mission files by suffix; any file starting "QGC WPL 110" is one too (ArduPilot's .txt missions)
MISSION_SUFFIXES = (".plan", ".waypoints", ".txt")


@dataclass
class MissionSource:
    """Items to upload (planner MissionItems), home (lat, lon deg, alt m AMSL), the Survey for the
    report, the swath width (m), and the plan files to write ({path name: text})."""

    items: list
    home: tuple[float, float, float] | None
    survey: Survey
    swath_width_m: float | None
    files: dict[str, str]
    summary: dict
    estimated_time_s: float


def _survey(scenario, field, altitude_m: float) -> tuple[Survey, float]:
    """What the report needs of the plan beyond its items (field lat/lon pairs or None, the sensor's
    footprint at ``altitude_m``, overlaps, cruise speed, the camera when the sensor is one), and the
    swath width (m)."""
    fov, side = _fov(scenario, altitude_m)
    camera = scenario.sensor if isinstance(scenario.sensor, Camera) else None
    overlaps = (scenario.front_overlap_pct / 100, scenario.side_overlap_pct / 100)
    return Survey(field, fov, *overlaps, scenario.airspeed_mps, camera), side


def _fov(scenario, altitude_m: float) -> tuple[FieldOfView, float]:
    side, front = scenario.sensor.footprint_m(altitude_m)
    return FieldOfView.from_footprint(side, front, altitude_m), side


def load(
    target: str | None,
    scenario_path: str | None,
    field_name: str | None = None,
    wind_ned: tuple[float, float, float] | None = None,
    turbulence: str | None = None,
) -> MissionSource:
    """Plan ``target`` (a field file; None = the scenario's field) or read it (a mission file).

    field_name: which field of a file holding several (its name or an attribute value).
    wind_ned: the wind forecast (m/s NED) a field is planned for (None: the scenario's [wind]; a
    calm one: the still-air plan); turbulence: the forecast's turbulence level (None: the scenario's);
    a mission file ignores both.
    Raises PlanningError (a ValueError) with a one-line reason on bad input.
    """
    scenario = load_scenario(scenario_path) if scenario_path else default_scenario()
    if target is not None and (Path(target).suffix.lower() in MISSION_SUFFIXES or is_waypoints_file(target)):
        mission = read_mission(target)
        altitude = scenario.altitude_m or 100.0
        survey, side = _survey(scenario, mission.polygons[0] if mission.polygons else None, altitude)
        return MissionSource(
            mission.items,
            mission.home,
            survey,
            side,
            {},
            {"items": len(mission.items)},
            _path_length_m(mission.items) / scenario.airspeed_mps,
        )
    if target is not None and not Path(target).is_file():
        raise PlanningError(f"field file {target!r} does not exist")
    scenario = with_forecast(scenario, wind_ned, turbulence)
    if target is None:
        plan = plan_survey(replace(scenario, field_name=field_name or scenario.field_name))
    else:
        record = select(read_fields(target), target, field_name)
        plan = plan_survey(scenario, record.geometry, record.no_fly)
    poly = plan.field.geodetic()
    outer = max(getattr(poly, "geoms", [poly]), key=lambda p: p.area)
    field = [(lat, lon) for lon, lat in list(outer.exterior.coords)[:-1]]
    survey, side = _survey(scenario, field, plan.coverage.altitude_m)
    files = {path.name: text for path, text in output_files(plan, Path("."), "mission").items()}
    return MissionSource(
        plan.items,
        plan.home,
        survey,
        side,
        files,
        plan.summary,
        float(plan.summary["estimated_time_s"]["total"]),
    )


def _path_length_m(items: list) -> float:
    """Length (m) of the polyline through the mission's positional items (a lower bound of the path)."""
    points = [(it.x * 1e-7, it.y * 1e-7) for it in items if it.x or it.y]
    if len(points) < 2:
        return 0.0
    lat, lon = np.array(points).T
    e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, lat[0], lon[0], 0.0)
    return float(np.hypot(np.diff(e), np.diff(n)).sum())


def write_plan_files(source: MissionSource, out_dir: Path) -> list[Path]:
    """Write the plan files into ``out_dir`` (all or nothing)."""
    files = {Path(out_dir) / name: text for name, text in source.files.items()}
    write_files(files)
    return list(files)
