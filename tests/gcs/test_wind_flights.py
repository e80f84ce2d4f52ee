"""Seeded survey flights in wind, in-process (gcs.runner.in_process, the same core and plant as `fly`):
the field planned for the wind flown (as `cropwing fly --wind` plans it) in 5-8 m/s with light
turbulence completes without a crash or height loss, on its lanes and with the field covered; the
envelope protection is what brings the PID baseline through."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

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
):
    """Plan the paper's field for ``plan_wind`` (None: the wind flown) and fly it in ``wind``."""
    source = mission_source.load(None, None, None, wind if plan_wind is None else plan_wind)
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
        seed=1,
        speed=None,
        out=Path("."),
        timeout_s=600.0,
        json=True,
        params=dict(params or {}),
    )
    sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
    summary = analyse(extract(sil.messages), source.survey).summary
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
def test_the_pid_baseline_flies_a_still_air_plan_through_a_5_mps_wind():
    # its roll loop once fed back the air-relative sideslip, which a gust moves directly: the
    # aircraft diverged and crashed here; the envelope's own recoveries are tests/autopilot/test_envelope.py
    wind = (0.0, 5.0, 0.0)  # 5 m/s from the west, light turbulence
    calm = (0.0, 0.0, 0.0)  # the still-air plan: the wider turns it needs in this wind are not planned
    sil, _, lost, crash = _fly("pid", wind, plan_wind=calm)
    assert sil.complete and crash is None and lost <= 15.0
