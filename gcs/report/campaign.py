"""A Monte Carlo campaign's figures (pure aggregate), its histograms and the controllers' measured
figures side by side (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gcs.report import tube
from gcs.report.plots import plt, save

#: the per-run summary figures aggregated over a campaign
FIGURES = (
    "cte_lane_rms_m",
    "cte_lane_max_m",
    "err_v_rms_mps",
    "err_h_rms_m",
    "coverage_pct",
    "max_surface_deg",
    "flight_time_s",
)
#: the figures drawn as histograms: summary key, axis label
HISTOGRAMS = (
    ("cte_lane_rms_m", "CTE on lanes, RMS [m]"),
    ("cte_lane_max_m", "CTE on lanes, max [m]"),
    ("coverage_pct", "coverage [%]"),
    ("max_surface_deg", "largest surface deflection [deg]"),
)


def aggregate(runs: list[dict]) -> dict:
    """Run and completion counts, median, 95th percentile, min and max of each of :data:`FIGURES`
    over the runs that have it (runs: per-run summaries), and the controller's figures pooled over
    the runs (``controller``: tube containment over every measured tick, violations and fallbacks
    summed; :func:`gcs.report.tube.pool`)."""
    out: dict = {"runs": len(runs), "completed": sum(1 for r in runs if r["mission_complete"])}
    out["controller"] = tube.pool(runs)
    for key in FIGURES:
        values = np.array([r[key] for r in runs if r.get(key) is not None], dtype=float)
        if len(values):
            out[key] = {
                "median": round(float(np.median(values)), 4),
                "p95": round(float(np.percentile(values, 95)), 4),
                "min": round(float(values.min()), 4),
                "max": round(float(values.max()), 4),
            }
    return out


def histograms(runs: dict[str, list[dict]], path: Path, title: str) -> Path:
    """One histogram per :data:`HISTOGRAMS` figure over the runs of each controller (``runs``:
    controller label -> its runs' summaries), overlaid, written to ``path``."""
    fig, axes = plt.subplots(1, len(HISTOGRAMS), figsize=(14, 3.8))
    for ax, (key, label) in zip(axes, HISTOGRAMS, strict=True):
        for name, rs in runs.items():
            values = [r[key] for r in rs if r.get(key) is not None]
            ax.hist(
                values,
                bins=max(5, min(30, len(values) // 2 or 1)),
                alpha=0.85 if len(runs) == 1 else 0.5,
                edgecolor="white",
                label=f"{name}: {len(values)} runs",
            )
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, path, dpi=110)


#: the controller figures drawn per controller: title, pooled key per axis (gcs.report.tube.pool)
CONTROLLER_PANELS = (
    ("tube containment [% of compared ticks]", "tube_{axis}_pct"),
    ("ticks outside X", "x_violations_{axis}"),
    ("ticks with the demand outside U", "u_violations_{axis}"),
    ("QP fallbacks", "fallbacks_{axis}"),
)


def controller_figures(aggregates: dict[str, dict], path: Path, title: str) -> Path:
    """Bars per controller and axis of :data:`CONTROLLER_PANELS` from each aggregate's pooled
    ``controller`` figures, written to ``path``. A figure a controller did not measure (PID and LQR
    have no tube) is marked "not measured" and drawn as no bar, never as 0 or 100 %."""
    names = list(aggregates)
    fig, axes = plt.subplots(1, len(CONTROLLER_PANELS), figsize=(4.2 * len(CONTROLLER_PANELS), 3.8))
    x = np.arange(len(names))
    for ax, (label, key) in zip(axes, CONTROLLER_PANELS, strict=True):
        tallest = 1.0
        for i, axis in enumerate(tube.AXES):
            values = [aggregates[n]["controller"].get(key.format(axis=axis)) for n in names]
            heights = [0.0 if v is None else float(v) for v in values]
            tallest = max(tallest, *heights)
            bars = ax.bar(x + (i - 0.5) * 0.38, heights, width=0.36, label=axis)
            for bar, v in zip(bars, values, strict=True):
                text = "not measured" if v is None else (f"{v:.1f}" if isinstance(v, float) else str(v))
                ax.annotate(
                    text,
                    (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center",
                    va="bottom",
                    fontsize=6,
                    rotation=90 if v is None else 0,
                )
        ax.set_ylim(0.0, 1.15 * tallest)
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    return save(fig, path, dpi=110)
