"""A Monte Carlo campaign's figures (pure aggregate) and its histogram figure (PNG)."""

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


def histograms(runs: list[dict], path: Path, title: str) -> Path:
    """One histogram per :data:`HISTOGRAMS` figure over the runs, written to ``path``."""
    fig, axes = plt.subplots(1, len(HISTOGRAMS), figsize=(14, 3.8))
    for ax, (key, label) in zip(axes, HISTOGRAMS, strict=True):
        values = [r[key] for r in runs if r.get(key) is not None]
        ax.hist(
            values,
            bins=max(5, min(30, len(values) // 2 or 1)),
            color="#3d85c6",
            edgecolor="white",
            label=f"{len(values)} runs",
        )
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, path, dpi=110)
