"""Seeded survey flights in wind, in-process (gcs.runner.in_process, the same core and plant as `fly`):
the field planned for the wind flown (as `cropwing fly --wind` plans it) in 5-8 m/s with light
turbulence completes without a crash or height loss, on its lanes and with the field covered; the
envelope protection is what brings the PID baseline through."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.wind_matrix import hp_ratio, turn_figures
from gcs import mission_source
from gcs.report import analyse, extract
from gcs.runner.crash import find_crash
from gcs.runner.hil import budget_s
from gcs.runner.in_process import fly_in_process
from gcs.runner.settings import Settings


def _fly(
    controller: str,
    wind: tuple[float, float, float],
    turbulence: str = "light",
    params=None,
    plan_wind: tuple[float, float, float] | None = None,
    turns: bool = False,
    seed: int = 1,
):
    """Plan the paper's field for ``plan_wind`` (None: the wind flown) and the turbulence flown, and fly
    it in ``wind``; ``turns``: the summary also has the turn figures of benchmarks/wind_matrix.py and
    the bank the plan assumed."""
    planned = wind if plan_wind is None else plan_wind
    source = mission_source.load(None, None, None, planned, None if turbulence == "none" else turbulence)
    s = Settings(
        target=None,
        scenario=None,
        airframe="mh850",
        controller=controller,
        variant=None,
        backend=None,
        weights=None,
        wind=wind,
        turbulence=turbulence,
        disturbance="paper",
        spread=0.1,
        seed=seed,
        speed=None,
        out=Path("."),
        timeout_s=600.0,
        json=True,
        params=dict(params or {}),
    )
    sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
    flight = extract(sil.messages)
    analysis = analyse(flight, source.survey)
    summary = dict(analysis.summary)
    if turns:
        summary.update(turn_figures(flight, analysis))
        summary["planned_bank_deg"] = source.summary["turns"]["max_bank_deg"]
    height = np.asarray(sil.alt) - source.home[2]
    return sil, summary, float(height[0] - height.min()), find_crash(sil.messages)


@pytest.mark.slow
@pytest.mark.parametrize(
    "controller, wind, coverage_pct, cte_rms_m",
    [
        # benchmarks/wind_matrix.py (seed 1) measures 99.7-100 % and 0.02-0.07 m at 5 m/s light;
        # a south wind across east-west lanes: the aircraft crabs 22 deg on every lane
        ("trmpc", (5.0, 0.0, 0.0), 99.0, 0.5),
        ("lqr", (0.0, -8.0, 0.0), 97.0, 1.0),
    ],
)
def test_the_plan_for_the_wind_flown_covers_the_field_on_its_lanes(controller, wind, coverage_pct, cte_rms_m):
    sil, summary, lost, crash = _fly(controller, wind)
    assert sil.complete and crash is None
    assert lost <= 15.0
    assert summary["lanes_flown"] == summary["lanes"]
    assert summary["coverage_pct"] >= coverage_pct
    assert summary["cte_lane_rms_m"] <= cte_rms_m


@pytest.mark.slow
def test_a_head_wind_near_the_airspeed_in_moderate_turbulence_loses_no_height_nor_the_lanes():
    """8 m/s from the east, moderate turbulence, seed 3 (benchmarks/wind_matrix.py): before the
    ground-speed floor and the slow-flight bank head-room the LQR banked +-35..52 deg at 1 Hz at 1-5
    m/s of ground speed into the wind and lost 20.2 m; before the turbulence plan it covered 98.7 %."""
    sil, summary, lost, crash = _fly("lqr", (0.0, -8.0, 0.0), "moderate", seed=3)
    assert sil.complete and crash is None
    assert lost <= 15.0, lost
    assert summary["coverage_pct"] >= 97.0
    assert summary["cte_lane_rms_m"] <= 2.0


@pytest.mark.slow
def test_a_gust_in_a_downwind_turn_leaves_the_trmpc_on_its_lanes():
    """8 m/s from the west, moderate turbulence, seed 1: a 6 m/s side gust in the turn onto the first
    lane. With the sideslip from the wind estimate's lag (4.5 m/s that was not there) the lateral MPC
    held the wings level against a -31 deg roll reference and entered the lane 32 m off: lane CTE RMS
    2.74 m; the lateral accelerometer's sideslip keeps it at 0.16 m."""
    sil, summary, lost, crash = _fly("trmpc", (0.0, 8.0, 0.0), "moderate", seed=1)
    assert sil.complete and crash is None and lost <= 15.0
    assert summary["cte_lane_rms_m"] <= 1.0
    assert summary["cte_lane_max_m"] <= 5.0
    assert summary["coverage_pct"] >= 97.0


@pytest.mark.slow
def test_the_pid_holds_height_through_a_downdraft_in_a_turn():
    """8 m/s from the south-west, moderate turbulence, seed 2: a 4-6 m/s downdraft for 15 s in a
    turn. Without the Dutch-roll damper the yaw rang at +-100 deg/s with the aileron saturated both
    ways and the PID lost 17.0 m."""
    wind = (5.656854, 5.656854, 0.0)  # from 225 deg: the air moves north-east
    sil, summary, lost, crash = _fly("pid", wind, "moderate", seed=2)
    assert sil.complete and crash is None
    assert lost <= 12.0, lost
    assert summary["coverage_pct"] >= 95.0


def test_the_pid_baseline_flies_a_still_air_plan_through_a_5_mps_wind():
    # an earlier roll loop fed back the air-relative sideslip unfiltered, at -0.53 rad/(m/s): a gust
    # drove the aileron to its limit, and the aircraft diverged and crashed here; the envelope's own
    # recoveries are tests/autopilot/test_envelope.py
    wind = (0.0, 5.0, 0.0)  # 5 m/s from the west, light turbulence
    calm = (0.0, 0.0, 0.0)  # the still-air plan: the wider turns it needs in this wind are not planned
    sil, _, lost, crash = _fly("pid", wind, plan_wind=calm)
    assert sil.complete and crash is None and lost <= 15.0


@pytest.mark.slow
def test_still_air_turns_are_smooth_and_the_lanes_as_good_as_before():
    # issue 10: roll within the bank the plan assumed + 2 deg, and the high-passed differential
    # elevon in the turns between lanes within 3x its RMS on the lanes (benchmarks/wind_matrix.py,
    # seed 1: x2.3-2.9 for the three controllers; LQR x4.0 before the fillets ran straight through
    # the lanes' ends and the lane order stopped reversing the bank)
    sil, summary, lost, crash = _fly("lqr", (0.0, 0.0, 0.0), turbulence="none", turns=True)
    assert sil.complete and crash is None and lost <= 15.0
    assert summary["coverage_pct"] >= 99.0
    assert summary["cte_lane_rms_m"] <= 0.25
    assert summary["turn_roll_max_deg"] <= summary["planned_bank_deg"] + 2.0
    assert hp_ratio(summary, "turn") <= 3.0
