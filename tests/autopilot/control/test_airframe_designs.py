"""Each airframe flies its own design, made at the condition flown: the default flight's AMSL
altitude (home + survey altitude) and the airframe's design airspeed, which is also its cruise
airspeed; an airframe without a design is refused with a one-line reason."""

import subprocess
import sys

import pytest

from autopilot.build import BuildError, VehicleConfig, build_vehicle
from autopilot.control.artifact import load
from autopilot.control.design.build import REFERENCE_ALTITUDE_M, design_airspeed
from sim.plant import DEFAULT_HOME, PlantConfig


def test_the_design_altitude_is_where_the_default_flight_flies():
    assert REFERENCE_ALTITUDE_M == DEFAULT_HOME[2] + PlantConfig().altitude
    for airframe in ("mh850", "aerosonde"):
        trim = load(airframe=airframe).trim
        assert trim.altitude_m == REFERENCE_ALTITUDE_M
        assert trim.airspeed_mps == design_airspeed(airframe)


@pytest.mark.parametrize("airframe", ["mh850", "aerosonde"])
def test_the_vehicle_flies_its_airframes_design_and_cruise_airspeed(airframe):
    vehicle = build_vehicle(VehicleConfig(airframe=airframe))
    art = vehicle.controller.artifact
    assert art.airframe == airframe
    assert vehicle.params["AIRSPEED_CRUISE"] == art.trim.airspeed_mps


def test_an_airframe_without_a_design_is_refused():
    # the zagi (B&M's data, first-edition propeller) trims level at 230 m only between 11.6 and
    # 13.55 m/s (elevons past -25 deg below, throttle past 1 above), narrower than a +-10 % airspeed
    # spread, with 19-24 deg of its 25 deg elevons spent on pitch trim: no design ships for it
    with pytest.raises(BuildError, match="zagi"):
        build_vehicle(VehicleConfig(airframe="zagi"))


def test_autopilot_airframe_without_a_design_is_exit_2_with_a_reason(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "autopilot", "--airframe", "zagi", "--state-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and "zagi" in res.stderr
