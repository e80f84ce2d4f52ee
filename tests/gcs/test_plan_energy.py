"""The energy estimate of a planned mission (gcs/planning/energy.py) and `cropwing plan` printing it."""

import dataclasses
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.constants import g

from gcs.planning import WindForecast, default_scenario, plan_survey
from gcs.planning.cli import main
from gcs.planning.energy import AIRCRAFT, MH850, aircraft, path_estimate, plan_estimate
from gcs.planning.errors import PlanningError

V = MH850.cruise_airspeed_mps
DATA = Path(__file__).parents[1] / "data"
LINE = re.compile(
    r"energy: (?P<wh>[\d.]+) Wh of (?P<usable>[\d.]+) Wh usable \((?P<pct>\d+) %\), "
    r"flight (?P<min>[\d.]+) min"
)


@pytest.fixture(scope="module")
def reference():
    return plan_survey(default_scenario())


def _straight(length_m, course_rad=0.0, n=20):
    s = np.linspace(0.0, length_m, n + 1)
    return np.column_stack([s * math.cos(course_rad), s * math.sin(course_rad)])


def test_the_table_holds_the_mh850_and_options_override_it():
    assert AIRCRAFT["mh850"] is MH850
    assert MH850.usable_wh == pytest.approx(MH850.battery_wh * (1.0 - MH850.reserve))
    assert MH850.level_power_w(V) == pytest.approx(MH850.cruise_power_w)
    a = aircraft("mh850", battery_wh=100.0, cruise_power_w=80.0, reserve=0.1)
    assert (a.battery_wh, a.cruise_power_w, a.reserve, a.usable_wh) == (100.0, 80.0, 0.1, pytest.approx(90.0))


def test_more_lanes_need_more_energy(reference):
    # half the altitude halves the footprint: twice the lanes over the same field
    low = plan_survey(dataclasses.replace(default_scenario(), altitude_m=50.0))
    assert len(low.lanes) > len(reference.lanes)
    e_ref, e_low = plan_estimate(reference, MH850), plan_estimate(low, MH850)
    assert e_low.energy_wh > e_ref.energy_wh * 1.5
    assert e_low.time_s > e_ref.time_s and e_low.turn_wh > e_ref.turn_wh


def test_zero_wind_is_the_still_air_plan_time_within_1_pct(reference):
    e = plan_estimate(reference, MH850)
    planned = reference.summary["estimated_time_s"]["total"]
    assert e.time_s == pytest.approx(planned, rel=0.01)
    calm = plan_survey(dataclasses.replace(default_scenario(), wind=WindForecast(0.0, 0.0)))
    assert plan_estimate(calm, MH850).energy_wh == pytest.approx(e.energy_wh, rel=1e-12)
    # the level part is the cruise power for that time
    assert e.level_wh == pytest.approx(MH850.cruise_power_w * e.time_s / 3600.0, rel=1e-9)


def test_a_wind_plan_takes_the_time_the_plan_expects_in_its_wind():
    plan = plan_survey(dataclasses.replace(default_scenario(), wind=WindForecast(0.0, 5.0)))
    e = plan_estimate(plan, MH850)
    assert e.time_s == pytest.approx(plan.summary["estimated_time_s"]["total"], rel=0.01)


@pytest.mark.parametrize("w", [2.0, 5.0, 8.0])
def test_head_and_tail_wind_legs_take_their_ground_speed(w):
    leg = _straight(1000.0)  # east
    head = path_estimate(leg, MH850, V, 32.0, 30.0, wind_ne_mps=(0.0, -w))
    tail = path_estimate(leg, MH850, V, 32.0, 30.0, wind_ne_mps=(0.0, w))
    still = path_estimate(leg, MH850, V, 32.0, 30.0)
    assert head.time_s == pytest.approx(1000.0 / (V - w), rel=1e-9)
    assert tail.time_s == pytest.approx(1000.0 / (V + w), rel=1e-9)
    assert still.time_s == pytest.approx(1000.0 / V, rel=1e-9)
    assert head.energy_wh > still.energy_wh > tail.energy_wh
    assert head.energy_wh == pytest.approx(MH850.cruise_power_w * 1000.0 / (V - w) / 3600.0, rel=1e-9)
    # there and back: the headwind leg costs more than the tailwind leg saves
    there_and_back = np.vstack([leg, leg[::-1][1:]])
    windy = path_estimate(there_and_back, MH850, V, 32.0, 30.0, wind_ne_mps=(0.0, w))
    calm = path_estimate(there_and_back, MH850, V, 32.0, 30.0)
    assert windy.time_s > calm.time_s
    # a crosswind slows the ground speed to sqrt(V^2 - w^2)
    cross = path_estimate(leg, MH850, V, 32.0, 30.0, wind_ne_mps=(w, 0.0))
    assert cross.time_s == pytest.approx(1000.0 / math.sqrt(V**2 - w**2), rel=1e-9)


def test_a_turn_at_the_planned_bank_costs_the_load_factor_on_the_induced_power(reference):
    r = reference.turn_radius_m
    bank = math.atan(V**2 / (g * r))
    assert math.degrees(bank) == pytest.approx(30.0)
    theta = np.linspace(0.0, 2.0 * math.pi, 721)
    circle = np.column_stack([r * np.sin(theta), r * (1.0 - np.cos(theta))])  # from (0, 0) heading east
    e = path_estimate(circle, MH850, V, r, 30.0, start_heading_rad=0.0, end_heading_rad=0.0)
    t = 2.0 * math.pi * r / V
    n2 = 1.0 / math.cos(bank) ** 2
    induced_w = MH850.cruise_power_w * MH850.induced_share
    assert e.time_s == pytest.approx(t, rel=1e-4)
    assert e.turn_wh == pytest.approx(induced_w * (n2 - 1.0) * t / 3600.0, rel=1e-3)
    # a steeper bank than the limit is never flown: a tighter path costs the limit's load factor
    tight = path_estimate(circle / 2.0, MH850, V, r, 30.0, start_heading_rad=0.0, end_heading_rad=0.0)
    assert tight.turn_wh == pytest.approx(e.turn_wh, rel=1e-3)
    # a straight leg has no turn
    assert path_estimate(_straight(500.0), MH850, V, r, 30.0).turn_wh == 0.0


def test_a_takeoff_adds_the_climb_to_the_survey_altitude(reference):
    climbing = plan_survey(dataclasses.replace(default_scenario(), takeoff=True))
    e0, e1 = plan_estimate(reference, MH850), plan_estimate(climbing, MH850)
    assert e0.climb_wh == 0.0
    assert e1.climb_wh == pytest.approx(1.0 * g * 100.0 / 0.5 / 3600.0)
    assert e1.energy_wh == pytest.approx(e0.energy_wh + e1.climb_wh)


def test_power_grows_away_from_cruise_and_with_the_load_factor():
    assert MH850.level_power_w(V, 1.2) > MH850.level_power_w(V)
    assert MH850.level_power_w(1.5 * V) > MH850.level_power_w(V)
    # flying faster costs more time-energy per metre too
    fast = path_estimate(_straight(1000.0), MH850, 1.5 * V, 32.0, 30.0)
    assert fast.energy_wh > path_estimate(_straight(1000.0), MH850, V, 32.0, 30.0).energy_wh


@pytest.mark.parametrize(
    "change",
    [
        {"battery_wh": -1.0},
        {"battery_wh": 0.0},
        {"battery_wh": math.nan},
        {"cruise_power_w": math.inf},
        {"reserve": 1.0},
        {"reserve": -0.01},
        {"reserve": math.nan},
        {"climb_efficiency": 0.0},
        {"induced_share": 1.5},
    ],
)
def test_bad_aircraft_figures_are_refused(change):
    with pytest.raises(PlanningError):
        dataclasses.replace(MH850, **change)


def test_cropwing_plan_prints_the_reference_survey_estimate(tmp_path):
    """The acceptance: `cropwing plan` (the built-in default field) prints its energy estimate."""
    proc = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "plan", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    match = LINE.search(proc.stderr)
    assert match, proc.stderr
    e = plan_estimate(plan_survey(default_scenario()), MH850)
    assert float(match["wh"]) == pytest.approx(e.energy_wh, abs=0.05)
    assert float(match["usable"]) == pytest.approx(MH850.usable_wh, abs=0.05)
    assert int(match["pct"]) == round(100 * e.fraction_of_usable)
    assert float(match["min"]) == pytest.approx(e.time_s / 60.0, abs=0.05)
    assert "warning" not in proc.stderr
    # the estimate changes no output: the default plan is still the golden mission
    assert (tmp_path / "olcenengo.waypoints").read_text() == (DATA / "mission.waypoints").read_text()


def test_json_has_the_estimate_and_the_options_change_it(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--json"]) == 0
    base = json.loads(capsys.readouterr().out)["energy"]
    assert base["usable_wh"] == pytest.approx(MH850.usable_wh, abs=1e-3) and base["fits_one_battery"]
    assert base["energy_wh"] == pytest.approx(base["level_wh"] + base["turn_wh"] + base["climb_wh"], abs=2e-3)
    argv = [
        "--out",
        str(tmp_path),
        "--json",
        "--battery-wh",
        "10",
        "--cruise-power-w",
        "120",
        "--reserve",
        "0",
    ]
    assert main(argv) == 0
    more = json.loads(capsys.readouterr().out)
    assert more["energy"]["usable_wh"] == pytest.approx(10.0)
    scale = 120.0 / MH850.cruise_power_w
    assert more["energy"]["level_wh"] == pytest.approx(scale * base["level_wh"], rel=1e-3)
    assert more["energy"]["time_s"] == base["time_s"]


def test_a_mission_one_battery_cannot_fly_is_warned_about(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--battery-wh", "3", "--json"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert not summary["energy"]["fits_one_battery"]
    assert summary["energy"]["fraction_of_usable"] > 1.0
    assert any("--sorties auto" in w for w in summary["warnings"])
    assert "cropwing plan: warning: the mission needs" in cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "olcenengo.geojson",
        "olcenengo.plan",
        "olcenengo.waypoints",
    ]


@pytest.mark.parametrize(
    "argv",
    [
        ["--battery-wh", "-74"],
        ["--battery-wh", "nan"],
        ["--battery-wh", "many"],
        ["--cruise-power-w", "0"],
        ["--cruise-power-w", "inf"],
        ["--reserve", "1"],
        ["--reserve", "-0.2"],
        ["--reserve", "nan"],
        ["--airframe", "glider"],
        ["--sorties", "0"],
        ["--sorties", "some"],
        ["--sorties", "2.5"],
    ],
)
def test_bad_energy_options_exit_2_with_one_line_and_no_files(argv, tmp_path, capsys):
    out = tmp_path / "out"
    try:
        status = main([*argv, "--out", str(out)])
    except SystemExit as exc:  # argparse's own refusals exit
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("cropwing plan: error:")
    assert not out.exists()
