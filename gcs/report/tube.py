"""The autopilot controller's measured figures, read from its telemetry (pure).

The autopilot sends them as NAMED_VALUE_FLOAT (autopilot/control/figures.py is the contract):
``TUBE_<AXIS>`` containment fraction (-1: nothing measured), ``TUBE_N<AXIS>`` MPC ticks measured,
``TUBE_W<AXIS>`` worst |x - z| / f, ``XVIOL_<AXIS>`` / ``UVIOL_<AXIS>`` ticks outside X / U,
``FALLB_<AXIS>`` QP fallbacks, ``SOFT_<AXIS>`` ticks whose plan needed slack, and
``QP_FALLBK`` / ``QP_SOLVES``; AXIS is LON or LAT. A controller without a tube (PID, LQR) sends the
X / U counts with ``TUBE_<AXIS>`` -1: its containment is None (not measured), never 100 %. The
last value of each name counts (they are running totals). :func:`figures` turns the last values
(gcs.report.telemetry.Flight.named_values) into one flat dict for a flight summary; :func:`pool`
combines several flights' dicts into a campaign aggregate, containment as contained ticks over
compared ticks.
"""

from __future__ import annotations

from collections.abc import Iterable

AXES = ("lon", "lat")
#: per-axis counts: summary name -> NAMED_VALUE_FLOAT prefix
_COUNTS = {"x_violations": "XVIOL", "u_violations": "UVIOL", "fallbacks": "FALLB", "soft_ticks": "SOFT"}


def figures(last: dict[str, float]) -> dict[str, float | int | None]:
    """From the last value of each NAMED_VALUE_FLOAT name, per axis: ``tube_<axis>_pct``,
    ``tube_<axis>_contained`` (None if not measured), ``tube_<axis>_ticks``, ``tube_<axis>_worst``
    (None without a compared tick), ``x_violations_<axis>``, ``u_violations_<axis>``,
    ``fallbacks_<axis>``, ``soft_ticks_<axis>`` (None when the autopilot did not send that count);
    then ``qp_fallbacks``, ``qp_solves``. Empty if the autopilot sent none."""
    if not last:
        return {}
    out: dict[str, float | int | None] = {}
    for axis in AXES:
        tag = axis.upper()
        if f"TUBE_{tag}" not in last:
            continue
        rate = last[f"TUBE_{tag}"]
        ticks = int(last.get(f"TUBE_N{tag}", 0))
        out[f"tube_{axis}_pct"] = None if rate < 0 else round(100.0 * rate, 2)
        out[f"tube_{axis}_ticks"] = ticks
        # the count itself (the fraction crosses the wire as a float32, exact to far below one tick)
        out[f"tube_{axis}_contained"] = None if rate < 0 else round(rate * ticks)
        worst = last.get(f"TUBE_W{tag}")
        # no compared tick (PID, LQR, or nothing flown yet): no worst ratio either
        out[f"tube_{axis}_worst"] = None if worst is None or not ticks else round(worst, 3)
        for count, prefix in _COUNTS.items():
            value = last.get(f"{prefix}_{tag}")
            out[f"{count}_{axis}"] = None if value is None else int(value)
    for key, name in (("qp_fallbacks", "QP_FALLBK"), ("qp_solves", "QP_SOLVES")):
        if name in last:
            out[key] = int(last[name])
    return out


def pool(flights: Iterable[dict]) -> dict[str, float | int | None]:
    """Several :func:`figures` dicts as one: containment over all measured ticks (contained ticks
    summed over ticks summed; None if no flight measured any), worst ratio the largest, counts
    summed. Flights without figures are skipped."""
    flights = [f for f in flights if f]
    out: dict[str, float | int | None] = {"flights": len(flights)}
    for axis in AXES:
        measured = [f for f in flights if f.get(f"tube_{axis}_contained") is not None]
        ticks = sum(int(f[f"tube_{axis}_ticks"]) for f in measured)
        contained = sum(int(f[f"tube_{axis}_contained"]) for f in measured)
        out[f"tube_{axis}_ticks"] = ticks
        out[f"tube_{axis}_contained"] = contained if measured else None
        out[f"tube_{axis}_pct"] = 100.0 * contained / ticks if ticks else None
        worst = [f[f"tube_{axis}_worst"] for f in flights if f.get(f"tube_{axis}_worst") is not None]
        out[f"tube_{axis}_worst"] = max(worst) if worst else None
        for count in _COUNTS:
            # a count no flight sent stays None (not measured), not 0
            sent = [int(f[f"{count}_{axis}"]) for f in flights if f.get(f"{count}_{axis}") is not None]
            out[f"{count}_{axis}"] = sum(sent) if sent else None
    for key in ("qp_fallbacks", "qp_solves"):
        out[key] = sum(int(f.get(key) or 0) for f in flights)
    return out
