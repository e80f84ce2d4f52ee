"""The controller's measured figures as the autopilot puts them on the wire.

Two standard MAVLink carriers, both readable from a tlog:
- NAMED_VALUE_FLOAT (name <= 10 characters, one value each), sent at mission end and on request:
  ``TUBE_LON`` / ``TUBE_LAT`` (tube containment, fraction of measured MPC ticks, -1 if none measured),
  ``TUBE_NLON`` / ``TUBE_NLAT`` (MPC ticks measured, so runs can be pooled),
  ``TUBE_WLON`` / ``TUBE_WLAT`` (worst |x - z| / f ratio), ``XVIOL_LON`` / ``XVIOL_LAT``,
  ``UVIOL_LON`` / ``UVIOL_LAT`` (ticks outside X, U), ``QP_FALLBK`` (QP fallbacks), ``QP_SOLVES``;
- one STATUSTEXT line (<= 50 characters) with the same figures for a person.
A controller without a tube (PID, LQR) has no per-axis figures and sends only the QP counters.
"""

from __future__ import annotations

from autopilot.control.api import ControllerStatus

#: MAVLink NAMED_VALUE_FLOAT names are at most 10 characters
NAME_LIMIT = 10
#: STATUSTEXT text field
TEXT_LIMIT = 50


def named_values(status: ControllerStatus) -> list[tuple[str, float]]:
    """(name, value) pairs for NAMED_VALUE_FLOAT, in a fixed order."""
    out: list[tuple[str, float]] = []
    for axis, fig in status.axes.items():
        tag = axis.upper()
        rate = fig.containment
        out += [
            (f"TUBE_{tag}", -1.0 if rate is None else rate),
            (f"TUBE_N{tag}", float(fig.tube_ticks)),
            (f"TUBE_W{tag}", fig.worst_tube_ratio),
            (f"XVIOL_{tag}", float(fig.x_violations)),
            (f"UVIOL_{tag}", float(fig.u_violations)),
        ]
    out += [("QP_FALLBK", float(status.qp_fallbacks)), ("QP_SOLVES", float(status.qp_solves))]
    return out


def status_text(status: ControllerStatus) -> str:
    """One STATUSTEXT line, e.g. ``tube lon 99.9% lat 100.0% X 0/0 U 2/0 fb 0``."""
    if not status.axes:
        return f"QP fallbacks {status.qp_fallbacks} of {status.qp_solves}"[:TEXT_LIMIT]
    lon, lat = status.axes["lon"], status.axes["lat"]

    def pct(rate: float | None) -> str:
        return "-" if rate is None else f"{100 * rate:.1f}%"

    text = (
        f"tube lon {pct(lon.containment)} lat {pct(lat.containment)} "
        f"X {lon.x_violations}/{lat.x_violations} U {lon.u_violations}/{lat.u_violations} "
        f"fb {status.qp_fallbacks}"
    )
    return text[:TEXT_LIMIT]
