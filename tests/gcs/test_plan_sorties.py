"""A plan one battery cannot fly, split into sorties (gcs/planning/sorties.py, planner.plan_lanes) and
`cropwing plan --sorties`."""

import dataclasses
import itertools
import json

import numpy as np
import pymap3d
import pytest
from shapely.geometry import MultiPolygon, Polygon

from gcs.planning import WindForecast, default_scenario, plan_survey, read_mission
from gcs.planning.cli import main
from gcs.planning.energy import MH850, plan_estimate
from gcs.planning.errors import PlanningError
from gcs.planning.fence import RTL_LOITER_RADIUS_M
from gcs.planning.planner import plan_lanes
from gcs.planning.sorties import balanced_cuts, fewest_sorties, run_energy_wh, split
from gcs.tlog import read_tlog
from mavwire.dialect import mav
from tests.gcs.gcs_testutil import run_cli

LAT0, LON0 = 45.3728, 8.2928


def _lonlat_polygon(ring):
    out = []
    for e, n in ring:
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, LAT0, LON0, 130.0)
        out.append((float(lon), float(lat)))
    return Polygon(out)


def _big_field():
    return _lonlat_polygon([(0, 0), (1500, 0), (1500, 900), (0, 900)])


def _two_parts():
    return MultiPolygon(
        [
            _lonlat_polygon([(0, 0), (400, 0), (400, 300), (0, 300)]),
            _lonlat_polygon([(700, 0), (1100, 0), (1100, 300), (700, 300)]),
        ]
    )


PLANS = {
    "reference, 3 Wh": (lambda: plan_survey(default_scenario()), 3.0),
    "reference in wind with take-off, 8 Wh": (
        lambda: plan_survey(
            dataclasses.replace(default_scenario(), takeoff=True, wind=WindForecast(-3.0, 2.0))
        ),
        8.0,
    ),
    "1.5 km x 900 m, 74 Wh": (lambda: plan_survey(default_scenario(), _big_field()), 74.0),
    "two parts, 10 Wh": (lambda: plan_survey(default_scenario(), _two_parts()), 10.0),
}


@pytest.fixture(scope="module", params=list(PLANS))
def case(request):
    make, battery = PLANS[request.param]
    plan = make()
    craft = dataclasses.replace(MH850, battery_wh=battery)
    return plan, craft, split(plan, craft)


def _key(lane):
    return (tuple(np.round(lane.start, 6)), tuple(np.round(lane.end, 6)), lane.strip)


def _lane_waypoints(items):
    """(lat, lon) of each lane's start and end: the waypoints around the camera trigger items."""
    out = []
    for k, item in enumerate(items):
        if item.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
            out.append((items[k - 1].x, items[k - 1].y))
    return out


def test_every_lane_is_in_exactly_one_sortie_in_flown_order(case):
    plan, craft, sorties = case
    assert len(sorties) >= 2, "each case needs more than one battery"
    assert sorties[0].first == 0 and sorties[-1].stop == len(plan.lanes)
    for a, b in itertools.pairwise(sorties):
        assert a.stop == b.first
    flown = [_key(lane) for s in sorties for lane in s.plan.lanes]
    assert flown == [_key(lane) for lane in plan.lanes]
    assert len(set(flown)) == len(flown)
    # the missions fly those lanes where the whole plan flies them
    waypoints = [wp for s in sorties for wp in _lane_waypoints(s.plan.items)]
    assert waypoints == _lane_waypoints(plan.items)


def test_each_sortie_fits_the_battery_and_returns_home(case):
    plan, craft, sorties = case
    for s in sorties:
        assert s.estimate.fits and s.estimate.energy_wh <= craft.usable_wh
        items = s.plan.items
        assert items[-1].command == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH
        assert items[0].command == (
            mav.MAV_CMD_NAV_TAKEOFF if plan.scenario.takeoff else mav.MAV_CMD_DO_CHANGE_SPEED
        )
        assert [i.seq for i in items] == list(range(len(items)))
        assert s.estimate.energy_wh == pytest.approx(plan_estimate(s.plan, craft).energy_wh)
    assert not plan_estimate(plan, craft).fits


def test_the_split_is_the_fewest_sorties_that_fit(case):
    plan, craft, sorties = case
    with pytest.raises(PlanningError, match="too few"):
        split(plan, craft, len(sorties) - 1)
    more = split(plan, craft, len(sorties) + 1)
    assert len(more) == len(sorties) + 1 and all(s.estimate.fits for s in more)


def test_a_run_costs_the_sum_of_its_pieces_as_its_own_mission():
    plan = plan_survey(dataclasses.replace(default_scenario(), takeoff=True))
    run = run_energy_wh(plan, MH850)
    n = len(plan.lanes)
    for i in range(n):
        for j in range(i + 1, n + 1):
            assert run[i, j] == pytest.approx(
                plan_estimate(plan_lanes(plan, i, j), MH850).energy_wh, rel=1e-9
            )
        assert np.all(np.isinf(run[i, : i + 1]))


def test_plan_lanes_of_every_lane_is_the_plan_itself():
    for scenario in (
        default_scenario(),
        dataclasses.replace(default_scenario(), takeoff=True, wind=WindForecast(0.0, 5.0)),
    ):
        plan = plan_survey(scenario)
        whole = plan_lanes(plan, 0, len(plan.lanes))
        assert whole.items == plan.items
        assert np.array_equal(whole.path, plan.path)
        assert whole.summary == plan.summary
    with pytest.raises(PlanningError):
        plan_lanes(plan, 3, 3)


def test_balanced_cuts_are_the_best_of_every_cut():
    plan = plan_survey(dataclasses.replace(default_scenario(), altitude_m=60.0))
    run = run_energy_wh(plan, MH850)
    n = len(plan.lanes)
    for count in (2, 3, 4):
        cuts = balanced_cuts(run, count)
        assert [c[0] for c in cuts[1:]] == [c[1] for c in cuts[:-1]]
        best = min(
            max(run[a, b] for a, b in itertools.pairwise((0, *inner, n)))
            for inner in itertools.combinations(range(1, n), count - 1)
        )
        assert max(run[a, b] for a, b in cuts) == pytest.approx(best)
    usable = max(run[a, b] for a, b in balanced_cuts(run, 3))
    assert fewest_sorties(run, usable) <= 3
    assert fewest_sorties(run, 0.5 * run.diagonal(offset=1).min()) == 0


def test_cli_sorties_auto_writes_one_mission_per_sortie(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--battery-wh", "6", "--sorties", "auto", "--json", "--fence"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    sorties = summary["sorties"]
    assert len(sorties) == 2 and "warning" not in cap.err
    assert sum(s["lanes"] for s in sorties) == summary["lanes"] == 8
    assert [s["first_lane"] for s in sorties] == [1, 1 + sorties[0]["lanes"]]
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(
        f"olcenengo_{k}.{ext}" for k in (1, 2) for ext in ("plan", "waypoints", "geojson", "fence")
    )
    assert summary["files"] == [f for s in sorties for f in s["files"]]
    for k, s in enumerate(sorties, 1):
        assert s["energy"]["fits_one_battery"] and s["energy"]["usable_wh"] == pytest.approx(4.8)
        for ext in ("plan", "waypoints"):
            mission = read_mission(tmp_path / f"olcenengo_{k}.{ext}")
            triggers = [i for i in mission.items if i.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
            assert len(triggers) == 2 * s["lanes"]
            assert mission.items[-1].command == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH


def test_cli_prints_the_list_of_sorties(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--battery-wh", "6", "--sorties", "2"]) == 0
    err = capsys.readouterr().err
    assert "split into 2 sorties" in err
    assert "sortie 1: lanes 1-" in err and "sortie 2: lanes " in err and "-8 of 8" in err
    assert f"wrote {tmp_path / 'olcenengo_2.waypoints'}" in err


def test_cli_sorties_on_a_mission_that_fits_writes_the_plan_as_it_is(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--sorties", "auto", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["sorties"]) == 1 and summary["sorties"][0]["lanes"] == 8
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "olcenengo.geojson",
        "olcenengo.plan",
        "olcenengo.waypoints",
    ]


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--battery-wh", "6", "--sorties", "1"], "too few"),
        (["--battery-wh", "6", "--sorties", "9"], "9 sorties for 8 lanes"),
        (["--battery-wh", "0.5", "--sorties", "auto"], "no split into sorties fits"),
        (["--battery-wh", "6", "--sorties", "auto", "--end", "loiter"], "--end rtl"),
    ],
)
def test_cli_sorties_that_cannot_be_exit_2(argv, needle, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert not out.exists()


@pytest.mark.slow
def test_a_later_sortie_flies_its_lanes_and_comes_home(tmp_path):
    """Sortie 2 of the reference survey split for a small battery, flown by `cropwing fly` (real sim
    and autopilot processes): every one of its lanes, then RTL back over home."""
    out = tmp_path / "plan"
    planned = run_cli("plan", "--out", str(out), "--battery-wh", "6", "--sorties", "auto", "--json")
    assert planned.returncode == 0, planned.stderr
    second = json.loads(planned.stdout)["sorties"][1]
    mission = out / "olcenengo_2.plan"
    flown = run_cli("fly", str(mission), "--out", str(tmp_path / "fly"), "--json", timeout=300)
    assert flown.returncode == 0, flown.stderr[-2000:]
    result = json.loads(flown.stdout)
    assert result["mission_complete"] and result["lanes_flown"] == second["lanes"]
    home = read_mission(mission).home
    last = [m for m in read_tlog(result["tlog"]) if m.get_type() == "GLOBAL_POSITION_INT"][-1]
    east, north, _ = pymap3d.geodetic2enu(last.lat * 1e-7, last.lon * 1e-7, 0.0, home[0], home[1], 0.0)
    assert np.hypot(east, north) < RTL_LOITER_RADIUS_M + 40.0
