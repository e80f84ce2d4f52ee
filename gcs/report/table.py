"""The human summary table (rich), printed on stderr so ``--json`` keeps stdout clean."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

ROWS = [
    ("mission_complete", "mission complete", ""),
    ("flight_time_s", "flight time (vehicle)", "s"),
    ("distance_m", "distance flown", "m"),
    ("lanes_flown", "lanes flown", ""),
    ("cte_lane_rms_m", "CTE on lanes, RMS", "m"),
    ("cte_lane_max_m", "CTE on lanes, max", "m"),
    ("cte_rms_m", "CTE whole mission, RMS", "m"),
    ("err_v_rms_mps", "err_V RMS", "m/s"),
    ("err_v_max_mps", "err_V max", "m/s"),
    ("err_h_rms_m", "err_h RMS", "m"),
    ("err_h_max_m", "err_h max", "m"),
    ("triggers", "camera shots", ""),
    ("coverage_pct", "coverage (planned overlap)", "%"),
    ("coverage_any_pct", "coverage (seen once)", "%"),
    ("max_surface_deg", "largest surface deflection", "deg"),
    # the controller's own figures (gcs/report/tube.py); "-": not measured (PID, LQR have no tube)
    ("tube_lon_pct", "tube containment, lon", "% of ticks"),
    ("tube_lat_pct", "tube containment, lat", "% of ticks"),
    ("x_violations_lon", "ticks outside X, lon", ""),
    ("x_violations_lat", "ticks outside X, lat", ""),
    ("u_violations_lon", "ticks demanding outside U, lon", ""),
    ("u_violations_lat", "ticks demanding outside U, lat", ""),
    ("qp_fallbacks", "QP fallbacks", ""),
]


def print_summary(
    summary: dict, title: str, extra: dict | None = None, console: Console | None = None
) -> None:
    console = console or Console(stderr=True)
    table = Table(title=title)
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for key, label, unit in ROWS:
        value = summary.get(key)
        if key == "lanes_flown" and value is not None:
            value = f"{value} / {summary.get('lanes')}"
        table.add_row(label, "-" if value is None else str(value), unit)
    for label, value in (extra or {}).items():
        table.add_row(label, str(value), "")
    console.print(table)


def print_comparison(console: Console, title: str, sil_summary: dict, sil_roll, runs: list) -> None:
    """The SIL column and one column per compared HIL run (:class:`gcs.report.discrepancy.ComparedRun`):
    the summary rows, the lane roll RMS and the gap to SIL."""
    table = Table(title=title)
    table.add_column("figure")
    for name in ["SIL", *(r.key.replace("hil", "HIL").replace("_", " ") for r in runs)]:
        table.add_column(name, justify="right")
    table.add_column("unit")

    def cell(value):
        return "-" if value is None else str(value)

    for key, label, unit in ROWS:
        table.add_row(label, *(cell(x.get(key)) for x in [sil_summary, *(r.summary for r in runs)]), unit)
    table.add_row("roll on lanes, RMS", cell(sil_roll), *(cell(r.roll_deg) for r in runs), "deg")
    for key, label, unit in (
        ("max_m", "gap to SIL, same tick, max", "m"),
        ("rms_m", "gap to SIL, same tick, RMS", "m"),
        ("path_max_m", "gap to SIL path, max", "m"),
        ("path_rms_m", "gap to SIL path, RMS", "m"),
        ("at_time_s", "largest gap at sim time", "s"),
    ):
        table.add_row(label, "", *(cell(r.d_summary.get(key)) for r in runs), unit)
    where = [f"E {r.d_summary.get('at_east_m')} N {r.d_summary.get('at_north_m')}" for r in runs]
    table.add_row("largest gap at (SIL)", "", *where, "m")
    console.print(table)
