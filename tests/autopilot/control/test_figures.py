"""The controller's measured figures on the wire: NAMED_VALUE_FLOAT names within MAVLink's 10
characters, one STATUSTEXT line within 50, the same numbers in both; the per-tick x - z samples
for the onboard log; every controller with an MPC design reports X and U per axis."""

import pytest

from autopilot.control.api import AxisFigures, ControllerStatus
from autopilot.control.factory import make_controller
from autopilot.control.figures import (
    ARRAY_LIMIT,
    NAME_LIMIT,
    TEXT_LIMIT,
    TubeErrorLog,
    named_values,
    status_text,
)


def _status() -> ControllerStatus:
    lon = AxisFigures(
        ticks=100, tube_ticks=99, contained=98, worst_tube_ratio=1.7, x_violations=2, fallbacks=3
    )
    lat = AxisFigures(
        ticks=100, tube_ticks=99, contained=99, worst_tube_ratio=0.4, u_violations=1, soft_ticks=4
    )
    return ControllerStatus(qp_solves=200, qp_fallbacks=3, axes={"lon": lon, "lat": lat})


def test_named_values_carry_every_figure_under_mavlink_names():
    values = dict(named_values(_status()))
    assert all(len(name) <= NAME_LIMIT for name in values)
    assert values["TUBE_LON"] == pytest.approx(98 / 99) and values["TUBE_LAT"] == 1.0
    assert values["TUBE_NLON"] == 99
    assert values["TUBE_WLON"] == 1.7 and values["XVIOL_LON"] == 2 and values["UVIOL_LAT"] == 1
    assert values["QP_FALLBK"] == 3 and values["QP_SOLVES"] == 200
    assert values["FALLB_LON"] == 3 and values["FALLB_LAT"] == 0
    assert values["SOFT_LAT"] == 4 and values["SOFT_LON"] == 0


def test_status_text_is_one_statustext():
    text = status_text(_status())
    assert len(text) <= TEXT_LIMIT
    assert text == "tube lon 99.0% lat 100.0% X 2/0 U 0/1 fb 3"


def test_nothing_measured_is_not_reported_as_contained():
    status = ControllerStatus(axes={"lon": AxisFigures(), "lat": AxisFigures()})
    assert dict(named_values(status))["TUBE_LON"] == -1.0
    assert status_text(status).startswith("tube lon - lat -")


@pytest.mark.parametrize("kind", ["pid", "lqr"])
def test_a_controller_without_a_tube_reports_x_and_u_with_its_tube_unmeasured(kind):
    ctrl = make_controller(kind)
    assert set(ctrl.status.axes) == {"lon", "lat"}
    values = dict(named_values(ctrl.status))
    assert values["TUBE_LON"] == -1.0 and values["TUBE_NLAT"] == 0  # not measured, not 100 %
    assert {"XVIOL_LON", "UVIOL_LAT", "QP_FALLBK"} <= set(values)
    assert status_text(ctrl.status).startswith("tube lon - lat - X 0/0 U 0/0")
    ctrl.reset()  # the reset keeps the figures on the status
    assert ctrl.status.axes["lon"] is ctrl.bounds.figures["lon"]
    assert TubeErrorLog().samples(ctrl.status) == []  # no tube: no x - z samples


def test_tube_error_log_gives_each_compared_tick_once():
    lon = AxisFigures(tube_ticks=1, last_error=(0.1, -0.2, 0.0, 0.3, 0.5), bound=(1, 2, 3, 4, 5))
    lat = AxisFigures(tube_ticks=0, bound=(1, 1, 1, 1))  # nothing compared yet
    status = ControllerStatus(axes={"lon": lon, "lat": lat})
    log = TubeErrorLog()
    [(name, n, data)] = log.samples(status)
    assert name == "XZ_LON" and len(name) <= NAME_LIMIT and n == 5 and len(data) == ARRAY_LIMIT
    assert data[:10] == [0.1, -0.2, 0.0, 0.3, 0.5, 1, 2, 3, 4, 5] and not any(data[10:])
    assert log.samples(status) == []  # the same tick is not logged twice
    lon.tube_ticks, lon.last_error = 2, (0.0,) * 5
    lat.tube_ticks, lat.last_error = 1, (0.01, 0.02, 0.03, 0.04)
    assert [s[0] for s in log.samples(status)] == ["XZ_LON", "XZ_LAT"]


def test_every_variant_exposes_both_axes():
    for variant in ("mayne", "chisci", "paper"):
        status = make_controller("trmpc", variant=variant).status
        assert set(status.axes) == {"lon", "lat"}
