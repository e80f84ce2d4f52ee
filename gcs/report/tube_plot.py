"""The figure robust-MPC papers show: per state, x - z at every compared MPC tick against the tube
bounds +-h_F(e_j) the variant claims (the TRMPC's DEBUG_FLOAT_ARRAY samples,
gcs.report.telemetry.Flight.tube_errors). One panel per state, a row per axis; each panel's title
gives the share of ticks that state stayed inside its bound (measured on the plotted samples).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gcs.report.plots import plt, save
from gcs.report.telemetry import Flight

#: state labels (units) per axis, in the design's state order
STATE_LABELS = {
    "lon": ("u [m/s]", "alpha [rad]", "theta [rad]", "q [rad/s]", "h~ [m]"),
    "lat": ("v [m/s]", "p [rad/s]", "r [rad/s]", "phi [rad]"),
}


def _label(axis: str, j: int) -> str:
    labels = STATE_LABELS.get(axis, ())
    return labels[j] if j < len(labels) and len(labels) else f"x{j + 1}"


def tube_figure(flight: Flight, title: str):
    """The matplotlib figure (one visible panel per state of every axis with samples), or None
    when the flight has no x - z samples (a PID or LQR flight, a vehicle that logs none)."""
    axes_data = {k: v for k, v in flight.tube_errors.items() if len(v["t"])}
    if not axes_data:
        return None
    cols = max(v["error"].shape[1] for v in axes_data.values())
    fig, grid = plt.subplots(len(axes_data), cols, figsize=(3.2 * cols, 2.8 * len(axes_data)), squeeze=False)
    for row, (axis, data) in zip(grid, axes_data.items(), strict=True):
        t, err, bound = data["t"], data["error"], data["bound"]
        n = err.shape[1]
        for j, ax in enumerate(row):
            if j >= n:
                ax.set_visible(False)
                continue
            inside = float(np.mean(np.abs(err[:, j]) <= bound[j])) if len(bound) == n else float("nan")
            ax.plot(t, err[:, j], lw=0.7, color="#3d85c6", label="x - z")
            if len(bound) == n:
                ax.axhline(bound[j], color="#cc0000", lw=0.9, ls="--", label="+-h_F")
                ax.axhline(-bound[j], color="#cc0000", lw=0.9, ls="--")
            ax.set_title(f"{axis} {_label(axis, j)}: inside {100 * inside:.1f} %", fontsize=8)
            ax.set_xlabel("time [s]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        row[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    return fig


def tube_errors(flight: Flight, path: Path, title: str) -> Path | None:
    """Write :func:`tube_figure` to ``path``; None (and no file) without samples."""
    fig = tube_figure(flight, title)
    return None if fig is None else save(fig, path, dpi=110)
