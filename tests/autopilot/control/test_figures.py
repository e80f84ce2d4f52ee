"""The controller's measured figures on the wire: NAMED_VALUE_FLOAT names within MAVLink's 10
characters, one STATUSTEXT line within 50, the same numbers in both."""

import pytest

from autopilot.control.api import AxisFigures, ControllerStatus
from autopilot.control.factory import make_controller
from autopilot.control.figures import NAME_LIMIT, TEXT_LIMIT, named_values, status_text


def _status() -> ControllerStatus:
    lon = AxisFigures(ticks=100, tube_ticks=99, contained=98, worst_tube_ratio=1.7, x_violations=2)
    lat = AxisFigures(ticks=100, tube_ticks=99, contained=99, worst_tube_ratio=0.4, u_violations=1)
    return ControllerStatus(qp_solves=200, qp_fallbacks=3, axes={"lon": lon, "lat": lat})


def test_named_values_carry_every_figure_under_mavlink_names():
    values = dict(named_values(_status()))
    assert all(len(name) <= NAME_LIMIT for name in values)
    assert values["TUBE_LON"] == pytest.approx(98 / 99) and values["TUBE_LAT"] == 1.0
    assert values["TUBE_NLON"] == 99
    assert values["TUBE_WLON"] == 1.7 and values["XVIOL_LON"] == 2 and values["UVIOL_LAT"] == 1
    assert values["QP_FALLBK"] == 3 and values["QP_SOLVES"] == 200


def test_status_text_is_one_statustext():
    text = status_text(_status())
    assert len(text) <= TEXT_LIMIT
    assert text == "tube lon 99.0% lat 100.0% X 2/0 U 0/1 fb 3"


def test_nothing_measured_is_not_reported_as_contained():
    status = ControllerStatus(axes={"lon": AxisFigures(), "lat": AxisFigures()})
    assert dict(named_values(status))["TUBE_LON"] == -1.0
    assert status_text(status).startswith("tube lon - lat -")


@pytest.mark.parametrize("kind", ["pid", "lqr"])
def test_a_controller_without_a_tube_reports_only_qp_counters(kind):
    status = make_controller(kind).status
    assert status.axes == {}
    assert [name for name, _ in named_values(status)] == ["QP_FALLBK", "QP_SOLVES"]
    assert status_text(status) == "QP fallbacks 0 of 0"


def test_every_variant_exposes_both_axes():
    for variant in ("mayne", "chisci", "paper"):
        status = make_controller("trmpc", variant=variant).status
        assert set(status.axes) == {"lon", "lat"}
