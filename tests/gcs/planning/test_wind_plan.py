"""Planning for a wind forecast (gcs.planning.wind): turns, crab, lane spacing, trigger, lead-in,
bearing, the summary, bad input; and that a calm forecast plans exactly the still-air mission."""

from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np
import pytest
from matplotlib.path import Path as PolyPath
from scipy.constants import g

from gcs import mission_source
from gcs.planning import PlanningError, default_scenario, load_scenario, plan_survey, read_mission
from gcs.planning import wind as wind_mod
from gcs.planning.cli import main
from gcs.planning.wind import WindForecast
from gcs.report.coverage import FieldOfView, coverage, footprint
from gcs.runner.settings import parser, settings_from
from mavwire.dialect import mav

VA = 13.5
TRIGGER = mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST


def _plan(wind: WindForecast | None, **changes):
    return plan_survey(dataclasses.replace(default_scenario(), wind=wind, **changes))


def test_a_forecast_blowing_from_the_west_moves_the_air_east():
    w = WindForecast.blowing_from(5.0, 270.0)
    assert (w.north_mps, w.east_mps) == pytest.approx((0.0, 5.0), abs=1e-12)
    assert w.from_deg == pytest.approx(270.0)
    assert w.design_speed_mps == 7.0
    assert WindForecast(-3.0, 0.0).from_deg == pytest.approx(0.0)


def test_a_calm_forecast_plans_the_still_air_mission_item_for_item():
    calm = plan_survey(default_scenario())
    assert _plan(WindForecast(0.0, 0.0)).items == calm.items
    assert calm.summary["wind"] is None


def test_the_turn_radius_holds_the_strongest_wind_at_the_bank_limit_less_the_reserve():
    plan = _plan(WindForecast.blowing_from(5.0, 270.0))
    # (Va + W + 2 m/s)^2 / (g tan(30 - 5 deg))
    assert plan.turn_radius_m == pytest.approx((VA + 7.0) ** 2 / (g * math.tan(math.radians(25.0))))
    turns = plan.summary["turns"]
    assert turns["bank_at_max_wind_deg"] == pytest.approx(25.0, abs=1e-3) and turns["bank_ok"]
    # ground-fixed arcs: the downwind part is the steepest, Vg^2 / (g R) at Vg = Va + W + margin
    bank = math.degrees(math.atan((VA + 7.0) ** 2 / (g * plan.turn_radius_m)))
    assert bank <= 30.0 - wind_mod.BANK_MARGIN_DEG + 1e-9


def test_crab_is_asin_of_the_worst_cross_wind_within_the_margins():
    w = WindForecast.blowing_from(5.0, 270.0)
    # lanes across the wind (north-south) see all of the 7 m/s design wind across them
    assert wind_mod.crab_deg(VA, w, 0.0) == pytest.approx(math.degrees(math.asin(7.0 / VA)))
    # lanes along it: the direction margin of 30 deg still puts 7 sin(30 deg) across
    assert wind_mod.crab_deg(VA, w, 90.0) == pytest.approx(math.degrees(math.asin(3.5 / VA)))
    narrow = WindForecast.blowing_from(5.0, 270.0, direction_margin_deg=0.0)
    assert wind_mod.crab_deg(VA, narrow, 90.0) == pytest.approx(0.0, abs=1e-9)


def _union_strip_m(side, front, trigger, beta_deg) -> float:
    """Brute force: the half-width (m) of the band every point of which some crabbed frame covers."""
    b = math.radians(beta_deg)
    rot = np.array([[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]])
    rect = np.array(
        [[front / 2, side / 2], [-front / 2, side / 2], [-front / 2, -side / 2], [front / 2, -side / 2]]
    )
    frames = [PolyPath(rect @ rot.T + [k * trigger, 0.0]) for k in range(-6, 7)]
    xs = np.linspace(0.0, trigger, 200)
    for y in np.arange(0.0, side, 0.02):
        pts = np.column_stack([xs, np.full_like(xs, y)])
        if not np.logical_or.reduce([f.contains_points(pts) for f in frames]).all():
            return y
    return side


@pytest.mark.parametrize("beta", [10.0, 21.7, 36.3])
def test_the_crabbed_strip_formula_matches_the_frames_drawn(beta):
    side, front, trigger = 64.0, 48.0, 9.6
    half = _union_strip_m(side, front, trigger, beta)
    # W_1 = w cos(b) + l sin(b) - d sin(2b), capped at w (the plan never counts on the crab)
    expected = min(side, wind_mod.covered_strip_m(side, front, trigger, beta, 1))
    assert 2 * half == pytest.approx(expected, abs=0.1) or (expected == side and 2 * half >= side - 0.1)


def _flown_coverage(plan, wind: WindForecast, roll_sign) -> float:
    """Share of the field the plan's shots see at least once when flown on its lanes in ``wind``
    (crabbed into it, body-fixed footprint), each lane rolled by roll_sign(lane) * ROLL_MARGIN_DEG,
    shots every trigger distance from the lane start to 5 m before its end (the acceptance radius)."""
    h, cov = plan.coverage.altitude_m, plan.coverage
    fov = FieldOfView.from_footprint(cov.footprint_side_m, cov.footprint_front_m, h)
    quads = []
    for i, lane in enumerate(plan.lanes):
        a, b = np.asarray(lane.start), np.asarray(lane.end)
        u = (b - a) / lane.length_m
        course = math.atan2(u[0], u[1])  # NED course of the track, clockwise from north
        across = -wind.east_mps * math.cos(course) + wind.north_mps * math.sin(course)
        yaw = course + math.asin(across / VA)  # the nose points into the wind
        roll = roll_sign(i) * math.radians(wind_mod.ROLL_MARGIN_DEG)
        for s in np.arange(0.0, lane.length_m - 5.0, cov.trigger_distance_m):
            e, n = a + s * u
            quads.append(footprint(e, n, h, roll, 0.0, yaw, fov))
    ring = np.asarray(plan.field.polygon.exterior.coords)
    return coverage(ring, quads, 1).fraction


@pytest.mark.parametrize("from_deg", [0.0, 45.0, 90.0])
@pytest.mark.parametrize("roll", [lambda i: 1.0, lambda i: -1.0, lambda i: (-1.0) ** i])
def test_the_wind_plan_covers_the_field_crabbed_and_rolled_where_the_still_air_plan_does_not(from_deg, roll):
    # the flown wind is the forecast's worst: 2 m/s stronger and 30 deg off
    forecast = WindForecast.blowing_from(5.0, from_deg)
    flown = WindForecast.blowing_from(7.0, from_deg + 30.0)
    assert _flown_coverage(_plan(forecast), flown, roll) >= 0.999
    assert _flown_coverage(plan_survey(default_scenario()), flown, roll) < 0.97


def test_the_wind_plan_leads_in_far_enough_for_the_guidance_to_converge_and_photographs_past_the_ends():
    plan = _plan(WindForecast.blowing_from(5.0, 270.0))
    wind = plan.summary["wind"]
    # ln(10 m / 0.5 m) / ((2/pi) 60 deg 0.08 1/m): the vector field's decay from a turn's overshoot
    assert wind["lead_in_m"] == pytest.approx(56.17, abs=0.01)
    # each lane: lead-in waypoint, lane-start waypoint, then the trigger that starts the camera
    starts = [i for i, m in enumerate(plan.items) if m.command == TRIGGER and m.param1 > 0]
    leads = [np.hypot(*(_enu(plan, plan.items[i - 1]) - _enu(plan, plan.items[i - 2]))) for i in starts]
    assert len(leads) == len(plan.lanes) and min(leads) == pytest.approx(56.17, abs=0.05)
    # every lane reaches past the field's east and west edges (200 m long field, 90 deg lanes)
    lengths = [lane.length_m for lane in plan.lanes]
    assert min(lengths) > 200.0 + 2 * (wind["lane_end_margin_m"][0] - 0.01)


def _enu(plan, item) -> np.ndarray:
    return np.asarray(plan.field.to_enu(item.lat_deg, item.lon_deg), float)


def test_the_summary_says_what_wind_was_assumed_and_what_the_plan_made_of_it():
    calm = plan_survey(default_scenario())
    plan = _plan(WindForecast.blowing_from(5.0, 0.0))
    wind = plan.summary["wind"]
    assert wind["forecast"]["speed_mps"] == 5.0 and wind["forecast"]["from_deg"] == pytest.approx(0.0)
    assert wind["turn_radius_m"] == pytest.approx(plan.turn_radius_m, abs=1e-3)
    assert wind["lane_spacing_m"][0] == pytest.approx(plan.lane_spacing_m, abs=1e-3)
    assert plan.lane_spacing_m < calm.lane_spacing_m
    assert wind["trigger_distance_m"] == pytest.approx(plan.coverage.trigger_distance_m, abs=1e-3)
    assert plan.coverage.trigger_distance_m <= calm.coverage.trigger_distance_m
    assert 0 < wind["crab_deg"][0] < 90 and wind["max_ground_speed_mps"] <= VA + 7.0
    assert wind["interval_at_max_ground_speed_s"] == pytest.approx(
        wind["trigger_distance_m"] / wind["max_ground_speed_mps"], abs=1e-3
    )
    # the time estimate is in the forecast wind, longer than the still-air path at airspeed
    assert plan.summary["estimated_time_s"]["total"] > plan.summary["path_length_m"]["total"] / VA * 0.9


def test_angle_wind_puts_the_lanes_along_the_wind_and_auto_is_no_slower_in_it():
    forecast = WindForecast.blowing_from(5.0, 300.0)
    along = _plan(forecast, angle_wind=True)
    assert along.angle_deg == pytest.approx(120.0)
    auto = _plan(forecast)
    across = _plan(forecast, angle_deg=30.0)
    t = lambda p: p.summary["estimated_time_s"]["total"]  # noqa: E731
    assert t(auto) <= 1.02 * min(t(along), t(across))
    with pytest.raises(PlanningError, match="need a wind forecast"):
        _plan(None, angle_wind=True)


def test_a_camera_that_cannot_fire_fast_enough_at_the_fastest_ground_speed_is_flagged(tmp_path):
    # a RedEdge-like camera, 50 % front overlap at 5 cm/px: a shot every 24 m, at most one each 1.5 s
    path = tmp_path / "camera.toml"
    field = (_default_scenario_path().parent / "olcenengo.geojson").as_posix()
    path.write_text(
        f'[field]\npath = "{field}"\n[sensor]\nkind = "camera"\nsensor_width_mm = 4.8\n'
        "sensor_height_mm = 3.6\nimage_width_px = 1280\nimage_height_px = 960\nfocal_length_mm = 5.4\n"
        "side_overlap_pct = 50\nfront_overlap_pct = 50\nmin_trigger_interval_s = 1.5\n"
        "[flight]\ngsd_cm = 5.0\n"
    )
    cam = load_scenario(path)
    assert plan_survey(cam).summary["trigger"]["ok"] is True
    plan = plan_survey(dataclasses.replace(cam, wind=WindForecast.blowing_from(6.0, 270.0)))
    fastest = plan.summary["wind"]["max_ground_speed_mps"]
    assert fastest > VA
    assert plan.summary["trigger"]["ok"] is False
    assert any(f"{fastest:g} m/s ground speed" in w for w in plan.warnings)


@pytest.mark.parametrize(
    "wind, message",
    [
        (WindForecast(0.0, 10.0), "headway"),
        (WindForecast(0.0, 12.0, speed_margin_mps=0.0), "headway"),
    ],
)
def test_a_wind_no_plan_can_hold_is_refused(wind, message):
    with pytest.raises(PlanningError, match=message):
        _plan(wind)


@pytest.mark.parametrize(
    "table, message",
    [
        ("speed_mps = 5\n", "needs from_deg"),
        ("speed_mps = 5\nfrom_deg = 90\nnorth_mps = 1\n", "not both"),
        ("gust = 3\n", "unknown wind setting 'gust'"),
        ("speed_mps = 'strong'\nfrom_deg = 0\n", "is not a finite number"),
        ("speed_mps = 5\nfrom_deg = 0\ndirection_margin_deg = 200\n", "outside [0, 180]"),
        ("north_mps = 13\n", "headway"),
        ("turbulence = 'wild'\n", "wind turbulence 'wild' is not one of none, light, moderate, severe"),
        ("turbulence = 3\n", "wind turbulence 3 is not a level name"),
    ],
)
def test_bad_wind_tables_are_refused_in_one_line(tmp_path, table, message):
    path = tmp_path / "s.toml"
    path.write_text("[sensor]\nside_m = 20\nfront_m = 20\nreference_altitude_m = 100\n[wind]\n" + table)
    with pytest.raises(PlanningError) as err:
        load_scenario(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_wind_table_plans_like_the_same_forecast_given_on_the_command_line(tmp_path, capsys):
    text = (default_path := _default_scenario_path()).read_text()
    path = tmp_path / "windy.toml"
    field = (default_path.parent / "olcenengo.geojson").as_posix()
    path.write_text(
        text.replace('path = "olcenengo.geojson"', f'path = "{field}"')
        + "\n[wind]\nspeed_mps = 5\nfrom_deg = 270\n"
    )
    from_file = plan_survey(load_scenario(path))
    out = tmp_path / "out"
    assert main(["--wind=0,5,0", "--out", str(out), "--json"]) == 0
    from_cli = read_mission(out / "olcenengo.plan").items
    assert [(m.command, m.x, m.y) for m in from_cli] == [(m.command, m.x, m.y) for m in from_file.items]
    assert json.loads(capsys.readouterr().out)["wind"]["forecast"]["from_deg"] == pytest.approx(270.0)


def _trigger_distances(plan) -> list[float]:
    return [m.param1 for m in plan.items if m.command == TRIGGER and m.param1 > 0]


@pytest.mark.parametrize(
    "wind, levels",
    [
        (WindForecast(0.0, 0.0), (("light", 2),)),
        (WindForecast.blowing_from(8.0, 315.0), (("light", 2), ("moderate", 2), ("severe", 3))),
    ],
)
def test_turbulence_shortens_the_trigger_and_nothing_else(wind, levels):
    """A light or moderate forecast halves the trigger distance of the windy plan, severe takes a
    third, and light halves the still-air plan's; lanes and path stay as they are (more photos cost
    no time)."""
    plans = {level: _plan(dataclasses.replace(wind, turbulence=level)) for level in ("none", *dict(levels))}
    calm = _trigger_distances(plans["none"])
    assert calm
    for level, divisor in levels:
        assert _trigger_distances(plans[level]) == pytest.approx([d / divisor for d in calm], abs=0.01)
        lanes = [(m.command, m.x, m.y) for m in plans[level].items if m.command != TRIGGER]
        assert lanes == [(m.command, m.x, m.y) for m in plans["none"].items if m.command != TRIGGER]
        assert plans[level].summary["photos"] > (divisor - 0.5) * plans["none"].summary["photos"]


@pytest.mark.parametrize("level", ["moderate", "severe"])
def test_a_calm_forecast_of_strong_turbulence_plans_for_gusts_from_any_direction(level):
    """Moderate or severe turbulence in still air is planned as a 0 m/s forecast with its margins:
    lanes spaced for the margin's crab and the roll at the shots, turns with bank in reserve, a
    lead-in; and the turbulence's trigger."""
    still = _plan(None)
    gusty = _plan(WindForecast(0.0, 0.0, turbulence=level))
    wind = gusty.summary["wind"]
    assert wind is not None and min(wind["crab_deg"]) == pytest.approx(
        math.degrees(math.asin(2.0 / VA)), abs=0.01
    )
    assert max(wind["lane_spacing_m"]) < still.summary["lane_spacing_m"] - 1.0
    assert gusty.turn_radius_m > still.turn_radius_m and wind["lead_in_m"] > still.scenario.band_m
    divisor = wind_mod.GUST_TRIGGER_DIVISOR[level]
    assert _trigger_distances(gusty)[0] <= _trigger_distances(still)[0] / divisor + 0.01


def test_the_camera_minimum_interval_bounds_the_turbulence_trigger():
    calm = _trigger_distances(_plan(None))[0]
    # 13.5 m/s (still air, no max wind) x 1 s: no shorter than 13.5 m, never longer than before
    slow = _plan(WindForecast(0.0, 0.0, turbulence="light"), min_trigger_interval_s=1.0)
    assert _trigger_distances(slow)[0] == pytest.approx(max(calm / 2, min(calm, VA * 1.0)), abs=0.01)


def test_fly_plans_for_the_turbulence_it_flies_in_and_plan_takes_it_on_the_command_line(tmp_path, capsys):
    def turbulence(*argv):
        args = parser("cropwing fly", "").parse_args([*argv, f"--out={tmp_path}"])
        return settings_from(args, time.localtime()).plan_turbulence()

    assert turbulence() is None and turbulence("--turbulence", "moderate") == "moderate"
    flown = mission_source.load(None, None, None, None, "light").items
    assert _trigger_distances(plan_survey(default_scenario()))[0] / 2 == pytest.approx(
        [m.param1 for m in flown if m.command == TRIGGER and m.param1 > 0][0], abs=0.01
    )
    assert main(["--turbulence", "light", "--out", str(tmp_path / "o"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["trigger"]["distance_m"] == pytest.approx(10.0)


def _default_scenario_path():
    from gcs.planning import missions_dir

    return missions_dir() / "olcenengo.toml"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--wind", "1,2"], "--wind 1,2 is not N,E,D"),
        (["--wind=-3"], "must be a wind speed of 0 m/s or more"),
        (["--wind-margins", "2,30"], "--wind-margins needs a wind forecast"),
        (["--wind=0,5,0", "--wind-margins", "2"], "--wind-margins '2' is not M/S,DEG"),
        (["--wind=0,11,0"], "headway"),
        (["--angle", "wind"], "need a wind forecast"),
    ],
)
def test_plan_cli_wind_errors_exit_2_in_one_line(tmp_path, capsys, argv, message):
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "o").exists()


def test_fly_plans_for_the_wind_it_flies_in_unless_told_otherwise(tmp_path):
    def forecast(*argv):
        args = parser("cropwing fly", "").parse_args([*argv, f"--out={tmp_path}"])
        return settings_from(args, time.localtime()).plan_forecast()

    assert forecast() is None
    assert forecast("--wind=0,-5,0") == (0.0, -5.0, 0.0)
    assert forecast("--wind=0,-5,0", "--plan-wind=1,-4,0") == (1.0, -4.0, 0.0)
    assert forecast("--wind=0,-5,0", "--plan-wind=0,0,0") == (0.0, 0.0, 0.0)
    windy = mission_source.load(None, None, None, (0.0, -5.0, 0.0))
    assert windy.summary["wind"]["forecast"]["from_deg"] == pytest.approx(90.0)
    assert (
        mission_source.load(None, None, None, (0.0, 0.0, 0.0)).items == plan_survey(default_scenario()).items
    )
    # a mission file is flown as it was planned, whatever the wind
    plan = tmp_path / "calm.plan"
    assert main(["--out", str(tmp_path), "--json"]) == 0
    (tmp_path / "olcenengo.plan").rename(plan)
    assert (
        mission_source.load(str(plan), None, None, (0.0, -5.0, 0.0)).items
        == mission_source.load(str(plan), None).items
    )


@pytest.mark.parametrize("seed", range(4))
def test_random_fields_in_random_winds_keep_the_turn_radius_and_cover_the_field(seed, shapes):
    from tests.gcs.planning.test_random_fields import _min_radius, _star

    rng = np.random.default_rng(100 + seed)
    forecast = WindForecast.blowing_from(float(rng.uniform(3.0, 8.0)), float(rng.uniform(0.0, 360.0)))
    plan = plan_survey(dataclasses.replace(default_scenario(), wind=forecast), shapes.polygon(_star(rng)))
    assert _min_radius(plan.path) >= plan.turn_radius_m * (1 - 1e-6)
    assert plan.summary["coverage_pct"] >= 95.0
    assert _flown_coverage(plan, forecast, lambda i: (-1.0) ** i) >= 0.97
