"""gcs/report/tube.py: the controller's figures read back from real MAVLink NAMED_VALUE_FLOAT bytes the
way every flight summary reads them (gcs.report.telemetry.extract, then figures), and pooled over flights."""

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from autopilot.control.api import AxisFigures, ControllerStatus
from autopilot.control.factory import make_controller
from autopilot.control.figures import named_values
from gcs.report.telemetry import extract
from gcs.report.tube import figures, pool


def _wire(status: ControllerStatus, time_ms: int = 1000) -> list:
    """named_values as NAMED_VALUE_FLOAT packed to bytes and parsed back, as a tlog reader sees them."""
    enc, dec = mav.MAVLink(None, srcSystem=1, srcComponent=1), mav.MAVLink(None)
    out = []
    for name, value in named_values(status):
        buf = mav.MAVLink_named_value_float_message(time_ms, name.encode(), value).pack(enc)
        out.extend(dec.parse_buffer(buf))
    return out


def flight_figures(messages: list) -> dict:
    """The figures of a flight's messages as a summary gets them, behind a vehicle heartbeat."""
    enc, dec = mav.MAVLink(None, srcSystem=1, srcComponent=1), mav.MAVLink(None)
    heartbeat = mav.MAVLink_heartbeat_message(
        mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 4, 3
    ).pack(enc)
    return figures(extract(dec.parse_buffer(heartbeat) + messages).named_values)


def _status(contained: int, ticks: int, xv: int = 0) -> ControllerStatus:
    lon = AxisFigures(
        ticks=ticks + 1, tube_ticks=ticks, contained=contained, worst_tube_ratio=2.5, x_violations=xv
    )
    lat = AxisFigures(ticks=ticks + 1, tube_ticks=ticks, contained=ticks, worst_tube_ratio=0.5)
    return ControllerStatus(qp_solves=2 * (ticks + 1), qp_fallbacks=1, axes={"lon": lon, "lat": lat})


def test_flight_figures_from_wire_messages_keep_the_last_value():
    msgs = _wire(_status(10, 100)) + _wire(_status(90, 100, xv=3), 2000)
    fig = flight_figures(msgs)
    assert fig["tube_lon_pct"] == pytest.approx(90.0) and fig["tube_lat_pct"] == pytest.approx(100.0)
    assert fig["tube_lon_ticks"] == 100 and fig["x_violations_lon"] == 3 and fig["u_violations_lat"] == 0
    assert (
        fig["tube_lon_worst"] == pytest.approx(2.5) and fig["qp_fallbacks"] == 1 and fig["qp_solves"] == 202
    )
    assert fig["tube_lon_contained"] == 90 and fig["fallbacks_lon"] == 0 and fig["soft_ticks_lat"] == 0


def test_counts_an_autopilot_did_not_send_are_none_not_zero():
    fig = flight_figures(_wire(_status(10, 100)))
    older = {k: v for k, v in fig.items() if not k.startswith(("fallbacks_", "soft_ticks_"))}
    pooled = pool([older])
    assert pooled["fallbacks_lon"] is None and pooled["soft_ticks_lat"] is None
    assert pool([older, fig])["fallbacks_lon"] == 0


def test_no_figures_and_unmeasured_tube():
    assert flight_figures([]) == {}
    fig = flight_figures(_wire(ControllerStatus(axes={"lon": AxisFigures(), "lat": AxisFigures()})))
    assert fig["tube_lon_pct"] is None and fig["tube_lon_ticks"] == 0
    assert fig["tube_lon_contained"] is None and fig["tube_lon_worst"] is None


@pytest.mark.parametrize("kind", ["pid", "lqr"])
def test_a_controller_without_a_tube_pools_to_unmeasured_containment_and_counted_violations(kind):
    ctrl = make_controller(kind)
    ctrl.status.axes["lon"].x_violations = 4  # as its BoxCounter would have counted them
    ctrl.status.axes["lat"].u_violations = 2
    fig = flight_figures(_wire(ctrl.status))
    out = pool([fig, fig])
    assert out["tube_lon_pct"] is None and out["tube_lat_pct"] is None and out["tube_lon_ticks"] == 0
    assert out["tube_lon_contained"] is None and out["tube_lon_worst"] is None
    assert out["x_violations_lon"] == 8 and out["u_violations_lat"] == 4 and out["qp_fallbacks"] == 0


def test_pool_weights_containment_by_ticks():
    a = flight_figures(_wire(_status(100, 100)))
    b = flight_figures(_wire(_status(0, 300, xv=2)))
    out = pool([a, b, {}])
    assert out["flights"] == 2
    assert out["tube_lon_pct"] == pytest.approx(25.0) and out["tube_lon_ticks"] == 400
    assert out["tube_lon_contained"] == 100 and out["tube_lat_contained"] == 400
    assert (
        out["x_violations_lon"] == 2
        and out["qp_fallbacks"] == 2
        and out["tube_lon_worst"] == pytest.approx(2.5)
    )
