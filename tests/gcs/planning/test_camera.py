"""Camera maths: QGC's worked example (survey-planning.md §1.1) and the trigger-interval check."""

import pytest

from gcs.planning.camera import Camera, FootprintSensor, coverage, trigger_check
from gcs.planning.errors import PlanningError

REDEDGE = Camera(4.8, 3.6, 1280, 960, 5.4, landscape=True)


def test_gsd_altitude_footprint_spacing_trigger():
    alt = REDEDGE.altitude_for_gsd(5.0)
    assert alt == pytest.approx(72.0, abs=1e-9)
    cov = coverage(REDEDGE, alt, 0.70, 0.80)
    assert (cov.footprint_side_m, cov.footprint_front_m) == pytest.approx((64.0, 48.0))
    assert cov.lane_spacing_m == pytest.approx(19.2)
    assert cov.trigger_distance_m == pytest.approx(9.6)
    assert cov.gsd_cm == pytest.approx((5.0, 5.0))


def test_gsd_uses_the_worse_axis_when_pixels_are_not_square():
    cam = Camera(6.0, 3.6, 1280, 960, 5.4)  # width axis coarser than height axis
    alt = cam.altitude_for_gsd(5.0)
    assert max(cam.gsd_cm(alt)) == pytest.approx(5.0)


def test_trigger_check_reports_the_overlap_that_works():
    cov = coverage(REDEDGE, 72.0, 0.70, 0.80)
    check = trigger_check(cov, 13.5, 1.0)
    assert check["interval_s"] == pytest.approx(9.6 / 13.5)
    assert not check["ok"]
    assert check["max_front_overlap_pct"] == pytest.approx(71.875)
    assert trigger_check(cov, 13.5, 0.5)["ok"]


def test_footprint_sensor_scales_with_altitude_and_paper_lanes_are_20_m():
    sensor = FootprintSensor(22.2222222, 22.2222222, 100.0)
    cov = coverage(sensor, 100.0, 0.10, 0.10)
    assert cov.lane_spacing_m == pytest.approx(20.0, abs=1e-6)
    assert coverage(sensor, 50.0, 0.10, 0.10).lane_spacing_m == pytest.approx(10.0, abs=1e-6)


def test_overlap_out_of_range_is_refused():
    with pytest.raises(PlanningError, match="side overlap 100 %"):
        coverage(REDEDGE, 72.0, 1.0, 0.5)
