"""The controller's measured figures as the autopilot puts them on the wire.

Two standard MAVLink carriers, both readable from a tlog:
- NAMED_VALUE_FLOAT (name <= 10 characters, one value each), sent at mission end and on request:
  ``TUBE_LON`` / ``TUBE_LAT`` (tube containment, fraction of measured MPC ticks, -1 if none measured),
  ``TUBE_NLON`` / ``TUBE_NLAT`` (MPC ticks measured, so runs can be pooled),
  ``TUBE_WLON`` / ``TUBE_WLAT`` (worst |x - z| / f ratio), ``XVIOL_LON`` / ``XVIOL_LAT``,
  ``UVIOL_LON`` / ``UVIOL_LAT`` (ticks outside X, U), ``FALLB_LON`` / ``FALLB_LAT`` (QP fallbacks per
  axis), ``SOFT_LON`` / ``SOFT_LAT`` (ticks whose plan needed slack), ``QP_FALLBK`` (QP fallbacks),
  ``QP_SOLVES``;
- one STATUSTEXT line (<= 50 characters) with the same figures for a person;
- DEBUG_FLOAT_ARRAY ``XZ_LON`` / ``XZ_LAT`` on the onboard log only, at every compared MPC tick
  (:class:`TubeErrorLog`): array_id n (the axis's state count), data = x - z per state (n floats)
  then the bounds h_F(e_j) the variant claims (n floats), physical deviation units -- the samples of
  the per-state plot of x - z against the tube that robust-MPC papers show.
A controller without a tube (PID, LQR) sends the same per-axis X and U counts (autopilot/control/
bounds.py) with its tube unmeasured (``TUBE_<AXIS>`` -1, ``TUBE_N<AXIS>`` 0); one without an MPC
design (a PID-only artifact) sends only the QP counters.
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
            (f"FALLB_{tag}", float(fig.fallbacks)),
            (f"SOFT_{tag}", float(fig.soft_ticks)),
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


#: DEBUG_FLOAT_ARRAY name prefix of the per-tick x - z samples (``XZ_LON``, ``XZ_LAT``)
ERROR_PREFIX = "XZ_"
#: DEBUG_FLOAT_ARRAY's data field
ARRAY_LIMIT = 58


class TubeErrorLog:
    """The x - z samples not yet logged: at most one per axis and compared MPC tick (pure)."""

    def __init__(self) -> None:
        self._seen: dict[str, tuple[int, int]] = {}

    def samples(self, status: ControllerStatus) -> list[tuple[str, int, list[float]]]:
        """(name, array_id, data) for every axis compared since the last call: data = x - z then
        the bounds, zero-padded to DEBUG_FLOAT_ARRAY's 58 floats; array_id = the state count."""
        out = []
        for axis, fig in status.axes.items():
            key = (id(fig), fig.tube_ticks)
            if not fig.last_error or self._seen.get(axis) == key:
                continue
            self._seen[axis] = key
            n = len(fig.last_error)
            data = [*fig.last_error, *fig.bound]
            out.append((f"{ERROR_PREFIX}{axis.upper()}", n, data + [0.0] * (ARRAY_LIMIT - len(data))))
        return out
