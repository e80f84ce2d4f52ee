"""The PID baseline flies a survey in wind: a 160 m x 40 m strip of the paper's field (three lanes, to
keep the flight short) planned for 5 m/s from the east and flown in it with light turbulence (seeded,
in-process: the core and plant `cropwing fly` runs). That wind used to put the PID in the ground; it
completes every lane without a crash and without losing more than 15 m of height."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs import mission_source
from gcs.report import analyse, extract
from gcs.runner.crash import find_crash
from gcs.runner.hil import budget_s
from gcs.runner.in_process import fly_in_process
from gcs.runner.settings import Settings
from sim.geo import LocalFrame

#: 5 m/s blowing from the east (NED: the air moves west)
WIND_FROM_EAST = (0.0, -5.0, 0.0)
#: the paper's field centre (deg, deg, m AMSL)
CENTRE = (45 + 22 / 60 + 22.2 / 3600, 8 + 17 / 60 + 34.3 / 3600, 130.0)


def _strip(path: Path, east_m: float, north_m: float) -> Path:
    """Write a GeoJSON rectangle of east_m x north_m (m) centred on the paper's field to ``path``."""
    frame = LocalFrame(*CENTRE)
    ring = []
    for e, n in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)):
        lat, lon, _ = frame.to_geodetic(n * north_m / 2, e * east_m / 2, 0.0)
        ring.append([lon, lat])
    feature = {
        "type": "Feature",
        "properties": {"name": "strip"},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    return path


@pytest.mark.slow
def test_pid_completes_a_survey_in_5_mps_wind_and_light_turbulence_without_losing_height(tmp_path):
    field = _strip(tmp_path / "strip.geojson", 160.0, 40.0)
    source = mission_source.load(str(field), None, None, WIND_FROM_EAST)
    s = Settings(
        target=None,
        scenario=None,
        airframe="mh850",
        controller="pid",
        variant=None,
        backend=None,
        weights=None,
        wind=WIND_FROM_EAST,
        turbulence="light",
        disturbance="paper",
        spread=0.1,
        seed=1,
        speed=None,
        out=tmp_path,
        timeout_s=600.0,
        json=True,
        params={},
    )
    sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
    summary = analyse(extract(sil.messages), source.survey).summary
    height = np.asarray(sil.alt) - source.home[2]
    assert sil.complete and find_crash(sil.messages) is None
    assert height[0] - height.min() <= 15.0
    assert summary["lanes_flown"] == summary["lanes"]
    assert summary["cte_lane_rms_m"] <= 1.0
