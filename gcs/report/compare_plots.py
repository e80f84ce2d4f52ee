"""The figures of `cropwing compare` (PNG): SIL and HIL trajectories over the field, their distance
tick by tick, and the true roll angle of each (the paper's Fig. 5 and 7).

Positions are east/north metres from home, times sim seconds, angles degrees on the axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gcs.report.discrepancy import ComparedRun
from gcs.report.plots import draw_field_and_lanes, plt, save, save_map

#: plot style per HIL run key: colour, line style
STYLE = {"hil": ("#cc0000", "-."), "hil_retuned": ("#1f9e3a", "-")}
SIL_COLOUR = "#1155cc"


def compare_figures(out: Path, runs: list[ComparedRun], sil_an, sil, delay_s: float) -> list[str]:
    """Write compare_trajectories.png, compare_discrepancy.png and compare_roll.png into ``out`` for
    the SIL flight (``sil``, its analysis ``sil_an``) and the HIL ``runs``; returns their paths."""
    fig, ax = plt.subplots(figsize=(9.5, 7.5))
    draw_field_and_lanes(ax, sil_an)
    sil_en = runs[0].d.sil_en
    ax.plot(sil_en[:, 0], sil_en[:, 1], color=SIL_COLOUR, lw=1.6, label="SIL (in-process)")
    for run in runs:
        colour, ls = STYLE[run.key]
        ax.plot(run.d.hil_en[:, 0], run.d.hil_en[:, 1], color=colour, lw=1.0, ls=ls, label=run.label)
        if len(run.d.t):
            i = int(np.argmax(run.d.distance))
            ax.plot(
                *run.d.sil_en[i],
                "o",
                color=colour,
                ms=6,
                label=f"largest gap, {run.key.replace('_', ' ')}: {run.d.distance[i]:.2f} m "
                f"at t = {run.d.t[i]:.1f} s",
            )
    title = f"SIL vs HIL trajectories (ground truth), board delay {delay_s:g} s"
    traj = save_map(fig, ax, title, out / "compare_trajectories.png")

    fig, ax = plt.subplots(figsize=(10, 4))
    for run in runs:
        colour, _ = STYLE[run.key]
        ax.plot(run.d.t, run.d.distance, lw=0.9, color=colour, label=f"|SIL - {run.label}|")
    gap = _save_time_plot(
        fig,
        ax,
        "horizontal distance, same tick [m]",
        f"SIL vs HIL discrepancy, board delay {delay_s:g} s",
        "upper left",
        out / "compare_discrepancy.png",
    )

    # the mechanism: a delayed roll loop rings on the lanes
    fig, ax = plt.subplots(figsize=(10, 4))
    sil_t = np.asarray(sil.t_usec, dtype=float) * 1e-6
    ax.plot(sil_t, np.degrees(sil.roll), color=SIL_COLOUR, lw=1.2, label="SIL (in-process)")
    for run in runs:
        colour, ls = STYLE[run.key]
        ax.plot(run.t_s, np.degrees(run.roll_rad), color=colour, lw=0.8, ls=ls, label=run.label)
    roll = _save_time_plot(
        fig,
        ax,
        "roll angle, ground truth [deg]",
        f"Roll angle, SIL vs HIL, board delay {delay_s:g} s",
        "upper right",
        out / "compare_roll.png",
    )
    return [str(traj), str(gap), str(roll)]


def _save_time_plot(fig, ax, ylabel: str, title: str, legend_loc: str, path: Path) -> Path:
    """Label a plot over sim time, write it to ``path`` and close it."""
    ax.set_xlabel("sim time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc=legend_loc, fontsize=8)
    return save(fig, path)
