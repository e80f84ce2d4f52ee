"""The survey planner's core: scenario in, lanes + flight path + MAVLink items + summary out (no I/O).

Holes in the field are ground without crop: lanes fly straight over them and the coverage counts the
crop around them. No-fly zones (the scenario's, or a field file's obstacles) are kept out of by
lanes, turns and the transit in, by ``no_fly_margin_m``; a plan that cannot do so is refused.
With a wind forecast (``Scenario.wind``) turns, lead-in, lane spacing, lane ends, trigger distance and
bearing follow :mod:`gcs.planning.wind`; without one (or with a calm one) the plan is the still-air one.

Frames: local ENU metres at the field centroid (x east, y north); headings counter-clockwise from
east inside, lane angles as compass bearings (degrees clockwise from north) at the edges. Altitudes
are metres above home (MAVLink frame 3), never taken from ENU up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
import shapely.ops
from scipy.constants import g
from shapely.geometry import LineString, MultiPolygon, Polygon

from gcs.planning import dubins, items
from gcs.planning import lanes as lanes_mod
from gcs.planning import order as order_mod
from gcs.planning import wind as wind_mod
from gcs.planning.camera import Camera, Coverage, coverage, trigger_check
from gcs.planning.errors import PlanningError
from gcs.planning.field_files import read_fields, select
from gcs.planning.fields import Field, min_width_m, project
from gcs.planning.scenario import SPEED_TYPES, Scenario

#: heading change between two waypoints on a turn arc
ARC_STEP_RAD = math.radians(30.0)
#: homes farther than this from the field are a mistake (often swapped lat/lon)
MAX_HOME_DISTANCE_M = 50_000.0
#: cost added to a turn that enters a no-fly zone, so the order avoids it whenever any order can
NO_FLY_PENALTY_M = 1e6
#: extra room (m) before a no-fly zone beyond run-out + turn radius, so a U-turn does not graze it
TURN_SLACK_M = 1.0
#: what the lane order counts (m) for each reversal of a turn's bank (see _route)
REVERSAL_PENALTY_M = 30.0
#: angle candidates fully planned after the quick estimate, besides the hull's edges
ANGLE_CANDIDATES = 2
#: pieces up to this many are ordered exactly while ranking angle candidates
CANDIDATE_EXACT_LIMIT = 8


@dataclass(frozen=True)
class LaneLayout:
    """How a plan's flown lanes are joined, kept so that a run of them can be planned as a mission of
    its own (:func:`plan_lanes`, the sorties of a split plan). ENU metres, heading rad (see the module
    docstring).

    start_state: where every mission starts, airborne over home (east, north, heading).
    lead_in_m, run_out_m: the straight flown before and after each lane.
    swath_m: the swath coverage is counted with.
    trigger: the trigger check of the whole plan (:func:`gcs.planning.camera.trigger_check`).
    keep_out: the no-fly zones grown by the margin (None without any).
    """

    start_state: tuple[float, float, float]
    lead_in_m: float
    run_out_m: float
    swath_m: float
    trigger: dict
    keep_out: Polygon | MultiPolygon | None = None


@dataclass
class SurveyPlan:
    """A planned survey. ENU metres in the field's frame; see the package docstring.

    lanes: lane pieces in flown order, each oriented in its flown direction.
    no_fly: ENU (Multi)Polygon of the no-fly zones (None without any); the path keeps out of it.
    path: (N, 2) ENU points of the flown path from the start state to the last lane's run-out.
    items: the MAVLink mission (seq 0 first; no home item).
    home: (lat_deg, lon_deg, alt_m AMSL).
    """

    scenario: Scenario
    field: Field
    lanes: list[lanes_mod.Lane]
    path: np.ndarray
    items: list[items.MissionItem]
    home: tuple[float, float, float]
    coverage: Coverage
    turn_radius_m: float
    angle_deg: float
    summary: dict
    warnings: list[str] = field(default_factory=list)
    no_fly: Polygon | MultiPolygon | None = None
    #: what :func:`plan_lanes` needs to plan a run of the lanes alone
    layout: LaneLayout | None = None

    @property
    def footprint_m(self) -> tuple[float, float]:
        """(across, along) sensor footprint on the ground (m)."""
        return self.coverage.footprint_side_m, self.coverage.footprint_front_m

    @property
    def lane_spacing_m(self) -> float:
        return self.coverage.lane_spacing_m


def turn_radius_m(airspeed_mps: float, wind_mps: float, max_bank_deg: float) -> float:
    """Ground-track turn radius (m) at the bank limit with the worst tailwind: (V+W)^2 / (g tan phi)."""
    return (airspeed_mps + wind_mps) ** 2 / (g * math.tan(math.radians(max_bank_deg)))


@dataclass(frozen=True)
class _Design:
    """How lanes are laid out and flown: the turn radius, lead-in and run-out (m), and per lane
    bearing the spacing, usable swath and trigger distance (:meth:`lanes_for`).

    Without a wind forecast every bearing gets the sensor's own spacing, swath and trigger distance
    (the still-air plan); with one, :func:`gcs.planning.wind.lane_geometry`'s.
    """

    scenario: Scenario
    cov: Coverage
    radius: float
    lead_in: float
    run_out: float
    wind: wind_mod.WindForecast | None

    def lanes_for(self, bearing_deg: float) -> wind_mod.LaneGeometry:
        """The lanes of ``bearing_deg``, their trigger shortened for the forecast's turbulence."""
        s, cov = self.scenario, self.cov
        if self.wind is None:
            geometry = wind_mod.LaneGeometry(
                cov.lane_spacing_m,
                cov.footprint_side_m,
                cov.trigger_distance_m,
                0.0,
                s.airspeed_mps + s.max_wind_mps,
            )
        else:
            geometry = wind_mod.lane_geometry(
                self.wind,
                bearing_deg,
                s.airspeed_mps,
                cov.altitude_m,
                (cov.footprint_side_m, cov.footprint_front_m),
                (s.side_overlap_pct / 100.0, s.front_overlap_pct / 100.0),
                cov.trigger_distance_m,
                s.min_trigger_interval_s,
            )
        turbulence = s.wind.turbulence if s.wind is not None else "none"
        return wind_mod.gust_trigger_m(geometry, turbulence, s.min_trigger_interval_s)


def _design(scenario: Scenario, cov: Coverage) -> _Design:
    """The still-air design, or the wind recipe when the scenario has a forecast of some wind or of
    moderate or severe turbulence (wind.GUSTY_TURBULENCE).

    A calm forecast of such turbulence is planned as a forecast of 0 m/s with its error margins:
    gusts crab the aircraft as a wind of the margin's speed from any direction would and roll it at
    the shots (the lanes), and need bank in reserve and a lead-in (the turns).
    """
    forecast = scenario.wind
    calm = forecast is None or forecast.speed_mps == 0
    if calm and scenario.angle_wind:
        raise PlanningError("lanes along the wind (--angle wind) need a wind forecast (--wind N,E,D)")
    gusty = forecast is not None and forecast.turbulence in wind_mod.GUSTY_TURBULENCE
    wind = None if forecast is None or (calm and not gusty) else forecast
    if wind is None:
        radius = turn_radius_m(scenario.airspeed_mps, scenario.max_wind_mps, scenario.max_bank_deg)
        return _Design(scenario, cov, radius, scenario.band_m, scenario.band_m, None)
    wind.check(scenario.airspeed_mps, scenario.max_bank_deg)
    radius = wind_mod.turn_radius_m(scenario.airspeed_mps, wind, scenario.max_bank_deg)
    lead = max(scenario.band_m, wind_mod.lead_in_m())
    return _Design(scenario, cov, radius, lead, scenario.band_m, wind)


@dataclass
class _Route:
    bearing_deg: float
    lanes: list[lanes_mod.Lane]
    nodes: list[int]
    entries: np.ndarray
    exits: np.ndarray
    cost: np.ndarray
    start_cost: np.ndarray
    end_cost: np.ndarray

    @property
    def length_m(self) -> float:
        return order_mod.path_cost(self.nodes, self.cost, self.start_cost, self.end_cost) + sum(
            float(np.hypot(*(self.exits[k, :2] - self.entries[k, :2]))) for k in self.nodes
        )

    def time_s(self, airspeed_mps: float, wind: wind_mod.WindForecast) -> float:
        """Estimated time (s) in the forecast wind: lanes at their ground speed, turns and transits
        at the airspeed (over a whole turn the wind roughly averages out)."""
        turns = order_mod.path_cost(self.nodes, self.cost, self.start_cost, self.end_cost)
        lanes = np.array([np.vstack([self.entries[k, :2], self.exits[k, :2]]) for k in self.nodes])
        seg = lanes[:, 1] - lanes[:, 0]
        vg = wind_mod.ground_speed_mps(
            airspeed_mps, (wind.north_mps, wind.east_mps), np.arctan2(seg[:, 1], seg[:, 0])
        )
        return turns / airspeed_mps + float(np.sum(np.hypot(seg[:, 0], seg[:, 1]) / vg))


def lane_states(
    lanes: list[lanes_mod.Lane], band_m: float, run_out_m: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Entry (lead-in start, ``band_m`` before the lane) and exit (run-out end, ``run_out_m``
    after it; default ``band_m``) states of every node 2*i + d."""
    run_out_m = band_m if run_out_m is None else run_out_m
    entries, exits = [], []
    for lane in lanes:
        a, b = np.asarray(lane.start), np.asarray(lane.end)
        u = (b - a) / max(lane.length_m, 1e-12)
        for p, q, v in ((a, b, u), (b, a, -u)):
            h = math.atan2(v[1], v[0])
            entries.append((*(p - band_m * v), h))
            exits.append((*(q + run_out_m * v), h))
    return np.asarray(entries), np.asarray(exits)


def _enters(path: dubins.DubinsPath, keep_out) -> bool:
    """Whether a path enters the keep-out area; arcs as chords every 10 deg (at most 0.4 % of R
    inside an arc)."""
    pts = [path.start[:2]] + [w[:2] for w in path.waypoints(math.radians(10.0))]
    return LineString(pts).intersects(keep_out)


def _penalise_no_fly(cost, start, end, start_state, entries, exits, home_xy, radius, keep_out) -> None:
    """Add NO_FLY_PENALTY_M to every turn, start transit and way home that enters the keep-out area.

    A path of length L from p to q stays inside the ellipse |x-p| + |x-q| <= L, so it cannot reach
    the area when dist(p, area) + dist(q, area) > L; only the remaining pairs are sampled.
    """
    shapely.prepare(keep_out)
    d_exit = shapely.distance(shapely.points(exits[:, :2]), keep_out)
    d_entry = shapely.distance(shapely.points(entries[:, :2]), keep_out)
    ks, ms = np.nonzero(np.isfinite(cost) & (d_exit[:, None] + d_entry[None, :] <= cost))
    for k, m, path in zip(ks, ms, dubins.shortest_many(exits[ks], entries[ms], radius), strict=True):
        if _enters(path, keep_out):
            cost[k, m] += NO_FLY_PENALTY_M
    d_start = float(shapely.distance(shapely.points(start_state[:2]), keep_out))
    ms = np.flatnonzero(d_start + d_entry <= start)
    firsts = np.repeat(np.asarray(start_state, float)[None, :], len(ms), axis=0)
    for m, path in zip(ms, dubins.shortest_many(firsts, entries[ms], radius), strict=True):
        if _enters(path, keep_out):
            start[m] += NO_FLY_PENALTY_M
    # the way home is flown straight (RTL)
    homeward = shapely.linestrings([[(x[0], x[1]), (home_xy[0], home_xy[1])] for x in exits])
    end[shapely.intersects(homeward, keep_out)] += NO_FLY_PENALTY_M


def _route(
    lanes: list[lanes_mod.Lane],
    bearing: float,
    start_state,
    home_xy,
    radius: float,
    band: tuple[float, float],
    keep_out,
    entry_point,
) -> _Route:
    entries, exits = lane_states(lanes, *band)
    n = len(entries)
    cost, reversals = dubins.lengths_and_reversals(exits[:, None, :], entries[None, :, :], radius)
    # a turn that rolls from one bank to the other costs more than its length: the order prefers
    # turns flown at one bank (between lanes closer than 2 R, a skip that opens the spacing)
    cost = cost + REVERSAL_PENALTY_M * reversals
    idx = np.arange(n)
    cost[idx, idx] = np.inf
    cost[idx, idx ^ 1] = np.inf
    start = dubins.lengths(np.asarray(start_state)[None, :], entries, radius)
    end = np.hypot(exits[:, 0] - home_xy[0], exits[:, 1] - home_xy[1])
    if keep_out is not None:
        _penalise_no_fly(cost, start, end, start_state, entries, exits, home_xy, radius, keep_out)
    if entry_point is not None:
        d = np.hypot(entries[:, 0] - entry_point[0], entries[:, 1] - entry_point[1])
        start = np.where(np.isclose(d, d.min(), atol=1e-6), start, np.inf)
    strips = [lane.strip for lane in lanes]
    # a candidate angle is only ranked: a small exact solve or the heuristic's best seed will do
    nodes = order_mod.order(cost, start, end, strips, exact_limit=CANDIDATE_EXACT_LIMIT, improve=False)
    return _Route(bearing, lanes, nodes, entries, exits, cost, start, end)


def _candidate_bearings(poly, spacing: float, swath: float, radius: float, band: float) -> list[float]:
    """Lane bearings (deg) worth planning: best quick estimates of lanes + turns, 10 deg apart."""
    hull = np.asarray(shapely.convex_hull(poly).exterior.coords)
    edges = np.diff(hull, axis=0)
    edge_bearings = np.mod(np.degrees(np.arctan2(edges[:, 0], edges[:, 1])), 180.0)
    bearings = np.unique(np.round(np.concatenate([np.arange(0.0, 180.0, 1.0), edge_bearings]), 9))
    theta = np.pi / 2 - np.radians(bearings)
    normal = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    proj = hull @ normal.T
    width = proj.max(axis=0) - proj.min(axis=0)
    count = np.where(width <= swath, 1, np.ceil((width - swath) / spacing - 1e-9) + 1)
    turn = math.pi * radius + max(0.0, spacing - 2 * radius)
    score = count * poly.area / np.maximum(width, 1e-9) + (count - 1) * turn + 2 * band * count
    # the quick estimate favours slightly oblique lanes; the longest hull edges and the narrowest
    # direction are where polygon optima usually lie, so they are always planned in full
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    rect = np.asarray(shapely.minimum_rotated_rectangle(poly).exterior.coords)
    side = (
        rect[1] - rect[0]
        if np.hypot(*(rect[1] - rect[0])) >= np.hypot(*(rect[2] - rect[1]))
        else rect[2] - rect[1]
    )
    chosen = [float(np.mod(np.degrees(np.arctan2(side[0], side[1])), 180.0))]
    for i in np.argsort(-lengths, kind="stable")[:2]:
        b = float(edge_bearings[i])
        if all(min(abs(b - c), 180 - abs(b - c)) >= 1.0 for c in chosen):
            chosen.append(b)
    for i in np.argsort(score, kind="stable"):
        b = float(bearings[i])
        if all(min(abs(b - c), 180 - abs(b - c)) >= 10.0 for c in chosen):
            chosen.append(b)
        if len(chosen) >= ANGLE_CANDIDATES + 1:
            break
    return chosen


def _entry_point(entry: str, poly) -> tuple[float, float] | None:
    if entry == "auto":
        return None
    minx, miny, maxx, maxy = poly.bounds
    return (minx if entry[1] == "w" else maxx, miny if entry[0] == "s" else maxy)


def plan_survey(
    scenario: Scenario, geometry: Polygon | MultiPolygon | None = None, no_fly: Sequence[Polygon] = ()
) -> SurveyPlan:
    """Plan a survey. ``geometry`` (lon, lat) overrides the scenario's field file when given;
    ``no_fly`` (lon, lat polygons, e.g. a field file's obstacles) adds to the scenario's zones.
    Without ``geometry`` the scenario's field file is read (its field ``field_name`` if it holds
    several), with the file's own no-fly zones."""
    warnings: list[str] = []
    if geometry is None:
        if scenario.field_path is None:
            raise PlanningError("the scenario names no field (set [field] path or give FIELD)")
        record = select(read_fields(scenario.field_path), scenario.field_path, scenario.field_name)
        geometry, no_fly = record.geometry, (*no_fly, *record.no_fly)
    fld, more = project(geometry, scenario.ground_altitude_m, scenario.repair)
    warnings += more
    poly = fld.polygon
    zones = fld.local_zones([*scenario.no_fly, *no_fly])

    sensor = scenario.sensor
    if scenario.gsd_cm is not None:
        assert isinstance(sensor, Camera)
        altitude = sensor.altitude_for_gsd(scenario.gsd_cm)
        if altitude > scenario.max_altitude_m:
            raise PlanningError(
                f"GSD {scenario.gsd_cm:g} cm/px needs {altitude:.1f} m altitude, above the "
                f"maximum {scenario.max_altitude_m:g} m"
            )
    else:
        altitude = float(scenario.altitude_m)
        if altitude > scenario.max_altitude_m:
            raise PlanningError(f"altitude {altitude:g} m is above the maximum {scenario.max_altitude_m:g} m")
    cov = coverage(sensor, altitude, scenario.side_overlap_pct / 100.0, scenario.front_overlap_pct / 100.0)
    spacing, swath = cov.lane_spacing_m, cov.footprint_side_m
    narrow = min_width_m(poly)
    if narrow < spacing:
        raise PlanningError(
            f"the field is {narrow:.1f} m across at its narrowest, narrower than one lane ({spacing:.1f} m)"
        )
    design = _design(scenario, cov)
    radius = design.radius

    if scenario.home is not None:
        home = scenario.home
    else:
        # the field's south-west corner: the outline vertex nearest the south-west of its bounding box
        xy = np.vstack([np.asarray(p.exterior.coords) for p in getattr(poly, "geoms", [poly])])
        minx, miny = xy.min(axis=0)
        sw = xy[np.argmin(np.hypot(xy[:, 0] - minx, xy[:, 1] - miny))]
        lat0, lon0 = fld.to_geodetic(sw[0], sw[1])
        home = (float(lat0), float(lon0), scenario.ground_altitude_m)
    hx, hy = (float(v) for v in fld.to_enu(home[0], home[1]))
    if math.hypot(hx, hy) > MAX_HOME_DISTANCE_M:
        raise PlanningError(
            f"home {home[0]:.6f}, {home[1]:.6f} is {math.hypot(hx, hy) / 1000:.0f} km from the "
            "field (lat/lon swapped?)"
        )
    start_state = (hx, hy, math.pi / 2.0)  # airborne over home heading north (the sim's start)

    keep_out = None if zones is None else zones.buffer(scenario.no_fly_margin_m)
    clearance = max(design.lead_in, design.run_out) + radius + TURN_SLACK_M
    entry = _entry_point(scenario.entry, poly)
    # a field in several parts: each part planned on its own (its own bearing), parts in transit order
    parts = _part_order(poly, (hx, hy))
    state, routes = start_state, []
    for i, part in enumerate(parts):
        end_xy = (hx, hy) if i == len(parts) - 1 else _nearest_xy(parts[i + 1], part)
        route = _best_route(part, design, clearance, state, end_xy, keep_out, entry if i == 0 else None)
        routes.append(route)
        state = tuple(route.exits[route.nodes[-1]])
    best = routes[0] if len(routes) == 1 else _joined(routes)
    geometries = [design.lanes_for(r.bearing_deg) for r in routes]
    # one trigger distance for the whole mission: the shortest any part needs (more photos only help);
    # in still air and no turbulence these are the coverage's own
    cov = replace(
        cov,
        lane_spacing_m=min(geo.spacing_m for geo in geometries),
        trigger_distance_m=min(geo.trigger_m for geo in geometries),
    )
    swath = min(geo.swath_m for geo in geometries)
    flown, path, mission, lengths = _assemble(
        best, fld, start_state, radius, scenario.band_m, altitude, cov, scenario, home
    )
    no_fly_summary = None
    if keep_out is not None:
        if LineString(path).intersects(keep_out):
            raise PlanningError(
                f"no lane order keeps the path {scenario.no_fly_margin_m:g} m out of the no-fly zones "
                f"(turn radius {radius:.0f} m); try another --angle, home or no_fly_margin_m"
            )
        if best.end_cost[best.nodes[-1]] >= NO_FLY_PENALTY_M:
            lengths["return"] -= NO_FLY_PENALTY_M
            warnings.append(
                "the straight way home (RTL) crosses a no-fly zone; set a rally point or --end loiter"
            )
        free = [
            lane
            for part, r, geo in zip(parts, routes, geometries, strict=True)
            for lane in lanes_mod.lanes_at(part, r.bearing_deg, geo.spacing_m, geo.count_swath_m)
        ]
        no_fly_summary = _no_fly_summary(poly, zones, flown, free, swath)
    fastest = max(geo.ground_speed_max_mps for geo in geometries)
    trig = trigger_check(cov, fastest, scenario.min_trigger_interval_s)
    if not trig["ok"]:
        warnings.append(
            f"trigger every {cov.trigger_distance_m:.1f} m is {trig['interval_s']:.2f} s at "
            f"{fastest:g} m/s ground speed, below the camera's "
            f"{scenario.min_trigger_interval_s:g} s; front overlap <= "
            f"{trig['max_front_overlap_pct']:.1f} % would work"
        )
    summary = _summary(
        scenario,
        fld,
        flown,
        path,
        mission,
        cov,
        radius,
        best.bearing_deg,
        lengths,
        trig,
        home,
        warnings,
        swath,
    )
    summary["wind"] = None
    if design.wind is not None:
        summary.update(_wind_summary(design, geometries, path, lengths, (hx, hy)))
    if no_fly_summary is not None:
        summary["no_fly"] = no_fly_summary
    if len(routes) > 1:
        summary["parts"] = [
            {
                "lanes": len(r.nodes),
                "lane_bearing_deg": round(r.bearing_deg, 3),
                "area_m2": round(part.area, 1),
            }
            for part, r in zip(parts, routes, strict=True)
        ]
    layout = LaneLayout(start_state, design.lead_in, design.run_out, swath, trig, keep_out)
    return SurveyPlan(
        scenario,
        fld,
        flown,
        path,
        mission,
        home,
        cov,
        radius,
        best.bearing_deg,
        summary,
        warnings,
        zones,
        layout,
    )


def plan_lanes(plan: SurveyPlan, first: int, stop: int) -> SurveyPlan:
    """The mission flying only the plan's flown lanes ``first`` to ``stop - 1``, in the plan's order
    and directions with the plan's turns between them, from the start over home and home again (the
    plan's own end item): one sortie of a split plan. ``plan_lanes(plan, 0, len(plan.lanes))`` is
    the plan's own mission.

    The summary is the plan's, its figures for these lanes (coverage counts only them).
    """
    layout = plan.layout
    if layout is None:
        raise PlanningError("this plan keeps no lane layout (plan it with plan_survey)")
    if not 0 <= first < stop <= len(plan.lanes):
        raise PlanningError(f"lanes {first} to {stop - 1} are not lanes of a {len(plan.lanes)}-lane plan")
    scenario, fld, cov, radius = plan.scenario, plan.field, plan.coverage, plan.turn_radius_m
    lanes = plan.lanes[first:stop]
    entries, exits = lane_states(lanes, layout.lead_in_m, layout.run_out_m)
    hx, hy = (float(v) for v in fld.to_enu(plan.home[0], plan.home[1]))
    end = np.hypot(exits[:, 0] - hx, exits[:, 1] - hy)
    nodes = [2 * i for i in range(len(lanes))]  # node 2i: lane i as it is oriented, i.e. as flown
    empty = np.empty((0, 0))
    route = _Route(plan.angle_deg, lanes, nodes, entries, exits, empty, empty, end)
    flown, path, mission, lengths = _assemble(
        route, fld, layout.start_state, radius, scenario.band_m, cov.altitude_m, cov, scenario, plan.home
    )
    if layout.keep_out is not None and LineString(path).intersects(layout.keep_out):
        raise PlanningError(
            f"the way from home to lane {first + 1} enters a no-fly zone (margin "
            f"{scenario.no_fly_margin_m:g} m); try another split, home or --angle"
        )
    summary = _summary(
        scenario,
        fld,
        flown,
        path,
        mission,
        cov,
        radius,
        plan.angle_deg,
        lengths,
        layout.trigger,
        plan.home,
        plan.warnings,
        layout.swath_m,
    )
    summary["wind"] = plan.summary["wind"]
    wind = scenario.wind
    if summary["wind"] is not None and wind is not None:
        # the time in the forecast wind, as the whole plan's (_wind_summary)
        v = scenario.airspeed_mps
        flown_s = wind_mod.path_time_s(path, v, wind)
        back_s = wind_mod.path_time_s(np.vstack([path[-1], (hx, hy)]), v, wind)
        summary["estimated_time_s"] = {
            "survey": round(flown_s - lengths["transit"] / v, 1),
            "total": round(flown_s + back_s, 1),
        }
        summary["turns"] = plan.summary["turns"]
    return SurveyPlan(
        scenario,
        fld,
        flown,
        path,
        mission,
        plan.home,
        cov,
        radius,
        plan.angle_deg,
        summary,
        list(plan.warnings),
        plan.no_fly,
        layout,
    )


def _wind_summary(design: _Design, geometries, path, lengths, home_xy) -> dict:
    """What the plan assumed of the wind and what it made of it; the time estimate in that wind."""
    wind, v = design.wind, design.scenario.airspeed_mps
    flown = wind_mod.path_time_s(path, v, wind)
    back = wind_mod.path_time_s(np.vstack([path[-1], home_xy]), v, wind)
    transit = lengths["transit"] / v
    fastest = max(geo.ground_speed_max_mps for geo in geometries)
    trigger = min(geo.trigger_m for geo in geometries)
    bank = math.degrees(math.atan((v + wind.design_speed_mps) ** 2 / (g * design.radius)))
    return {
        "wind": {
            "forecast": wind.as_dict(),
            "design_speed_mps": round(wind.design_speed_mps, 3),
            "turn_radius_m": round(design.radius, 3),
            "bank_reserve_deg": wind_mod.BANK_MARGIN_DEG,
            "lead_in_m": round(design.lead_in, 2),
            "lane_spacing_m": [round(geo.spacing_m, 3) for geo in geometries],
            "swath_m": [round(geo.swath_m, 3) for geo in geometries],
            "crab_deg": [round(geo.crab_deg, 2) for geo in geometries],
            "roll_margin_deg": wind_mod.ROLL_MARGIN_DEG,
            "lane_end_margin_m": [round(geo.end_margin_m, 2) for geo in geometries],
            "trigger_distance_m": round(trigger, 3),
            "max_ground_speed_mps": round(fastest, 3),
            "interval_at_max_ground_speed_s": round(trigger / fastest, 3),
        },
        "estimated_time_s": {"survey": round(flown - transit, 1), "total": round(flown + back, 1)},
        "turns": {
            "radius_m": round(design.radius, 3),
            "max_bank_deg": design.scenario.max_bank_deg,
            "bank_at_max_wind_deg": round(bank, 3),
            "bank_ok": bank <= design.scenario.max_bank_deg + 1e-9,
            "u_turns_need_skip": min(geo.spacing_m for geo in geometries) < 2 * design.radius,
        },
    }


def _no_fly_summary(poly, zones, flown, free, swath) -> dict:
    """What the no-fly zones cost: the crop inside them and the coverage lost against the same lanes
    planned without any zone."""
    with_zones = lanes_mod.coverage_fraction(poly, flown, swath)
    without = lanes_mod.coverage_fraction(poly, free, swath)
    return {
        "zones": len(getattr(zones, "geoms", [zones])),
        "crop_inside_m2": round(poly.intersection(zones).area, 1),
        "coverage_without_zones_pct": round(100.0 * without, 3),
        "coverage_cost_pct": round(100.0 * (without - with_zones), 3),
    }


def _best_route(part, design: _Design, clearance, start_state, end_xy, keep_out, entry) -> _Route:
    """The ordered route over one connected part of the field at its best bearing: the shortest, or
    in a wind forecast the quickest in that wind.

    clearance: how far lanes stop short of a no-fly zone (m).
    """
    scenario, wind, radius = design.scenario, design.wind, design.radius
    band = (design.lead_in, design.run_out)
    if scenario.angle_wind:
        bearings = [_along_wind_deg(wind)]
    elif scenario.angle_deg is not None:
        bearings = [float(np.mod(scenario.angle_deg, 180.0))]
    else:
        # the quick estimate ranks bearings with the still-air spacing; each is then planned in full
        cov = design.cov
        bearings = _candidate_bearings(part, cov.lane_spacing_m, cov.footprint_side_m, radius, design.lead_in)
        if wind is not None:
            along = _along_wind_deg(wind)
            for b in (along, np.mod(along + 90.0, 180.0)):
                if all(min(abs(b - c), 180 - abs(b - c)) >= 1.0 for c in bearings):
                    bearings.append(float(b))
    routes, refused = [], []
    for b in bearings:
        try:
            geo = design.lanes_for(b)
        except PlanningError as exc:  # a bearing too crabbed for the sensor: another may do
            refused.append(exc)
            continue
        reach = clearance + geo.end_margin_m
        pieces = lanes_mod.lanes_at(part, b, geo.spacing_m, geo.count_swath_m, keep_out, reach)
        pieces = [lanes_mod.extended(lane, geo.end_margin_m) for lane in pieces]
        routes.append(_route(pieces, b, start_state, end_xy, radius, band, keep_out, entry))
    if not routes:
        raise refused[0]
    if wind is None:
        best = min(routes, key=lambda r: r.length_m)
    else:
        best = min(routes, key=lambda r: r.time_s(scenario.airspeed_mps, wind))
    strips = [lane.strip for lane in best.lanes]
    best.nodes = order_mod.order(best.cost, best.start_cost, best.end_cost, strips)
    return best


def _along_wind_deg(wind: wind_mod.WindForecast) -> float:
    """The lane bearing (deg, [0, 180)) along the forecast wind."""
    return float(np.mod(wind.from_deg, 180.0))


def _part_order(poly, home_xy) -> list[Polygon]:
    """The field's connected parts, nearest first from home, then each nearest to the one before."""
    remaining = list(getattr(poly, "geoms", [poly]))
    if len(remaining) == 1:
        return remaining
    here = shapely.Point(home_xy)
    out = []
    while remaining:
        k = min(range(len(remaining)), key=lambda i: remaining[i].distance(here))
        here = remaining.pop(k)
        out.append(here)
    return out


def _nearest_xy(target, source) -> tuple[float, float]:
    """The point of ``target`` nearest to ``source`` (where the transit to the next part aims)."""
    p = shapely.ops.nearest_points(target, source)[0]
    return (p.x, p.y)


def _joined(routes: list[_Route]) -> _Route:
    """Ordered routes of several parts as one route: lanes and states concatenated, strips numbered on.

    Only the fields _assemble reads are kept: turn and start costs of a joined route are not defined.
    """
    lanes, nodes, entries, exits = [], [], [], []
    strip0 = 0
    for r in routes:
        offset = 2 * len(lanes)
        lanes += [lanes_mod.Lane(lane.strip + strip0, lane.start, lane.end) for lane in r.lanes]
        strip0 = max(lane.strip for lane in lanes) + 1
        nodes += [offset + k for k in r.nodes]
        entries.append(r.entries)
        exits.append(r.exits)
    end = np.full(2 * len(lanes), np.inf)
    end[nodes[-1]] = routes[-1].end_cost[routes[-1].nodes[-1]]
    empty = np.empty((0, 0))
    return _Route(
        routes[0].bearing_deg, lanes, nodes, np.vstack(entries), np.vstack(exits), empty, empty, end
    )


def _assemble(route: _Route, fld: Field, start_state, radius, band, altitude, cov, scenario, home):
    """Flown lanes, dense path, mission items and path lengths for an ordered route."""
    lane_accept = min(5.0, max(1.0, band / 2.0))
    arc_accept = round(radius * math.sin(ARC_STEP_RAD / 2.0), 1)
    enu_points: list[tuple[float, float, float]] = []  # (east, north, acceptance)
    kinds: list[str] = []
    dense = [np.asarray(start_state[:2])[None, :]]
    flown = []
    transit = survey = 0.0

    def connect(q0, q1):
        path = dubins.shortest(q0, q1, radius)
        for wp in path.waypoints(ARC_STEP_RAD)[:-1]:
            enu_points.append((wp[0], wp[1], arc_accept))
            kinds.append("arc")
        dense.append(path.sample(2.0)[1:, :2])
        return path.length_m

    state = start_state
    for i, node in enumerate(route.nodes):
        lane = route.lanes[node // 2]
        a, b = (lane.start, lane.end) if node % 2 == 0 else (lane.end, lane.start)
        flown.append(lanes_mod.Lane(lane.strip, a, b))
        length = connect(state, route.entries[node])
        if i == 0:
            transit = length
        else:
            survey += length
        e, x = route.entries[node], route.exits[node]
        for (px, py), kind in (
            ((e[0], e[1]), "lead_in"),
            (a, "lane_start"),
            (b, "lane_end"),
            ((x[0], x[1]), "run_out"),
        ):
            enu_points.append((px, py, lane_accept))
            kinds.append(kind)
        dense.append(np.array([a, b, x[:2]]))
        survey += float(np.hypot(x[0] - e[0], x[1] - e[1]))
        state = tuple(x)
    path = np.vstack(dense)

    pts = np.asarray(enu_points)
    lat, lon = fld.to_geodetic(pts[:, 0], pts[:, 1])
    mission: list[items.MissionItem] = []
    if scenario.takeoff:
        mission.append(items.takeoff(home[0], home[1], altitude, scenario.takeoff_pitch_deg))
    mission.append(items.change_speed(scenario.airspeed_mps, SPEED_TYPES[scenario.speed_type]))
    for la, lo, (_, _, acc), kind in zip(lat, lon, pts, kinds, strict=True):
        mission.append(items.waypoint(float(la), float(lo), altitude, acc))
        if kind == "lane_start":
            mission.append(items.camera_trigger_distance(cov.trigger_distance_m))
        elif kind == "lane_end":
            mission.append(items.camera_trigger_distance(0.0))
    if scenario.end == "rtl":
        mission.append(items.return_to_launch())
    else:
        c = fld.polygon.centroid
        clat, clon = fld.to_geodetic(c.x, c.y)
        mission.append(items.loiter_unlimited(float(clat), float(clon), altitude, math.ceil(radius)))
    back = float(route.end_cost[route.nodes[-1]])
    return flown, path, items.renumber(mission), {"transit": transit, "survey": survey, "return": back}


def _summary(scenario, fld, flown, path, mission, cov, radius, bearing, lengths, trig, home, warnings, swath):
    poly = fld.polygon
    v = scenario.airspeed_mps
    total = lengths["transit"] + lengths["survey"] + lengths["return"]
    photos = sum(int(math.floor(lane.length_m / cov.trigger_distance_m + 1e-6)) + 1 for lane in flown)
    lat, lon = fld.to_geodetic(path[:, 0], path[:, 1])
    outside = shapely.distance(shapely.points(path), poly)
    bank_wind = math.degrees(math.atan((v + scenario.max_wind_mps) ** 2 / (g * radius)))
    gsd = cov.gsd_cm
    return {
        "field": {
            "area_m2": round(poly.area, 1),
            "area_ha": round(poly.area / 1e4, 3),
            "holes": sum(len(p.interiors) for p in getattr(poly, "geoms", [poly])),
            "origin_lat_deg": fld.origin[0],
            "origin_lon_deg": fld.origin[1],
        },
        "home": {"lat_deg": home[0], "lon_deg": home[1], "alt_m_amsl": home[2]},
        "altitude_m": round(cov.altitude_m, 3),
        "gsd_cm_per_px": None if gsd is None else {"width": round(gsd[0], 4), "height": round(gsd[1], 4)},
        "footprint_m": {"across": round(cov.footprint_side_m, 3), "along": round(cov.footprint_front_m, 3)},
        "lanes": len(flown),
        "strips": len({lane.strip for lane in flown}),
        "lane_spacing_m": round(cov.lane_spacing_m, 3),
        "lane_bearing_deg": round(bearing, 3),
        "coverage_pct": round(100.0 * lanes_mod.coverage_fraction(poly, flown, swath), 3),
        "path_length_m": {
            "survey": round(lengths["survey"], 1),
            "transit": round(lengths["transit"], 1),
            "return": round(lengths["return"], 1),
            "total": round(total, 1),
        },
        "estimated_time_s": {"survey": round(lengths["survey"] / v, 1), "total": round(total / v, 1)},
        "photos": photos,
        "trigger": {
            "distance_m": round(cov.trigger_distance_m, 3),
            "interval_s": round(cov.trigger_distance_m / v, 3),
            "interval_at_max_wind_s": round(trig["interval_s"], 3),
            "min_interval_s": trig["min_interval_s"],
            "ok": trig["ok"],
            "max_front_overlap_pct": round(trig["max_front_overlap_pct"], 2),
        },
        "turns": {
            "radius_m": round(radius, 3),
            "max_bank_deg": scenario.max_bank_deg,
            "bank_at_max_wind_deg": round(bank_wind, 3),
            "bank_ok": bank_wind <= scenario.max_bank_deg + 1e-9,
            "u_turns_need_skip": cov.lane_spacing_m < 2 * radius,
        },
        "bbox": {
            "lat_min": float(lat.min()),
            "lat_max": float(lat.max()),
            "lon_min": float(lon.min()),
            "lon_max": float(lon.max()),
            "max_excursion_m": round(float(outside.max()), 1),
        },
        "items": len(mission),
        "warnings": list(warnings),
    }
