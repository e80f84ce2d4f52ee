"""The autopilot controller's measured figures, read from its telemetry (pure).

The autopilot sends them as NAMED_VALUE_FLOAT (autopilot/control/figures.py is the contract):
``TUBE_<AXIS>`` containment fraction (-1: nothing measured), ``TUBE_N<AXIS>`` MPC ticks measured,
``TUBE_W<AXIS>`` worst |x - z| / f, ``XVIOL_<AXIS>`` / ``UVIOL_<AXIS>`` ticks outside X / U, and
``QP_FALLBK`` / ``QP_SOLVES``; AXIS is LON or LAT. The last value of each name counts (they are
running totals). :func:`figures` turns the last values (gcs.report.telemetry.Flight.named_values)
into one flat dict for a flight summary;
:func:`pool` combines several flights' dicts into a campaign aggregate, weighting containment by
the ticks measured.
"""

from __future__ import annotations

from collections.abc import Iterable

AXES = ("lon", "lat")
_COUNTS = ("x_violations", "u_violations")


def figures(last: dict[str, float]) -> dict[str, float | int | None]:
    """From the last value of each NAMED_VALUE_FLOAT name: ``tube_<axis>_pct`` (None if not
    measured), ``tube_<axis>_ticks``, ``tube_<axis>_worst``, ``x_violations_<axis>``,
    ``u_violations_<axis>``, ``qp_fallbacks``, ``qp_solves``. Empty if the autopilot sent none."""
    if not last:
        return {}
    out: dict[str, float | int | None] = {}
    for axis in AXES:
        tag = axis.upper()
        if f"TUBE_{tag}" not in last:
            continue
        rate = last[f"TUBE_{tag}"]
        out[f"tube_{axis}_pct"] = None if rate < 0 else round(100.0 * rate, 2)
        out[f"tube_{axis}_ticks"] = int(last.get(f"TUBE_N{tag}", 0))
        worst = last.get(f"TUBE_W{tag}")
        out[f"tube_{axis}_worst"] = None if worst is None else round(worst, 3)
        for count, prefix in zip(_COUNTS, ("XVIOL", "UVIOL"), strict=True):
            out[f"{count}_{axis}"] = int(last.get(f"{prefix}_{tag}", 0))
    for key, name in (("qp_fallbacks", "QP_FALLBK"), ("qp_solves", "QP_SOLVES")):
        if name in last:
            out[key] = int(last[name])
    return out


def pool(flights: Iterable[dict]) -> dict[str, float | int | None]:
    """Several :func:`figures` dicts as one: containment over all measured ticks, worst ratio
    the largest, counts summed. Flights without figures are skipped."""
    flights = [f for f in flights if f]
    out: dict[str, float | int | None] = {"flights": len(flights)}
    for axis in AXES:
        ticks = sum(int(f.get(f"tube_{axis}_ticks") or 0) for f in flights)
        contained = sum(
            (f[f"tube_{axis}_pct"] or 0.0) / 100.0 * int(f.get(f"tube_{axis}_ticks") or 0)
            for f in flights
            if f.get(f"tube_{axis}_pct") is not None
        )
        out[f"tube_{axis}_ticks"] = ticks
        out[f"tube_{axis}_pct"] = 100.0 * contained / ticks if ticks else None
        worst = [f[f"tube_{axis}_worst"] for f in flights if f.get(f"tube_{axis}_worst") is not None]
        out[f"tube_{axis}_worst"] = max(worst) if worst else None
        for count in _COUNTS:
            out[f"{count}_{axis}"] = sum(int(f.get(f"{count}_{axis}") or 0) for f in flights)
    for key in ("qp_fallbacks", "qp_solves"):
        out[key] = sum(int(f.get(key) or 0) for f in flights)
    return out
