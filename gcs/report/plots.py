"""The report's figures as PNG files (matplotlib, no display needed).

- ``trajectory.png``: the flown path over the field with lanes, swaths, camera footprints and shots
  (the paper's Fig. 5);
- ``errors.png``: err_V, err_h and cross-track error against time, lanes shaded (Fig. 6);
- ``commands.png``: elevon and throttle commands (when the log has them);
- ``coverage.png``: images per field cell against the planned multiplicity.

Maps are east/north metres from home; time axes are vehicle (sim) seconds.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from gcs.report.metrics import Analysis  # noqa: E402
from gcs.report.telemetry import Flight  # noqa: E402
from mavwire.hil import SURFACE_FULL_SCALE_RAD  # noqa: E402


def _swath(a, b, width: float) -> np.ndarray:
    d = np.subtract(b, a)
    length = np.hypot(*d)
    if length == 0:
        return np.array([a, a, a, a])
    side = np.array([d[1], -d[0]]) / length * width / 2
    return np.array([np.add(a, side), np.add(b, side), np.subtract(b, side), np.subtract(a, side)])


def draw_field_and_lanes(ax, an: Analysis, swath_width_m: float | None = None) -> None:
    """The field polygon and the planned lanes (with their swaths when ``swath_width_m`` is given), in
    east/north metres from home."""
    if an.field_en is not None:
        ax.add_patch(
            Polygon(an.field_en, closed=True, facecolor="#d9ead3", edgecolor="#38761d", lw=1.5, label="field")
        )
    for i, leg in enumerate(lane for lane in an.legs if lane.is_lane):
        if swath_width_m:
            ax.add_patch(
                Polygon(
                    _swath(leg.a, leg.b, swath_width_m),
                    closed=True,
                    facecolor="#fff2a8",
                    alpha=0.45,
                    edgecolor="none",
                    label="swath" if i == 0 else None,
                )
            )
    draw_legs(ax, [leg for leg in an.legs if leg.is_lane], "lane", color="#b45f06", lw=1.0, ls="--")


def draw_legs(ax, legs: list, label: str, **style) -> None:
    """Each leg as a straight line from its start to its end, the first one labelled."""
    for i, leg in enumerate(legs):
        ax.plot([leg.a[0], leg.b[0]], [leg.a[1], leg.b[1]], label=label if i == 0 else None, **style)


def save_map(fig, ax, title: str, path: Path) -> Path:
    """Label an east/north map (equal axes, legend outside on the right), write it to ``path``, close it."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.85, bbox_to_anchor=(1.01, 1.0))
    return save(fig, path)


def save(fig, path: Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (PNG) and close it."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def trajectory(an: Analysis, path: Path, title: str, swath_width_m: float | None) -> Path:
    fig, ax = plt.subplots(figsize=(9, 7.5))
    draw_field_and_lanes(ax, an, swath_width_m)
    for i, quad in enumerate(an.footprints):
        ax.add_patch(
            Polygon(
                quad,
                closed=True,
                fill=False,
                edgecolor="#3d85c6",
                lw=0.4,
                alpha=0.6,
                label="camera footprint" if i == 0 else None,
            )
        )
    draw_legs(ax, [leg for leg in an.legs if not leg.is_lane], "other legs", color="0.6", lw=0.7, ls=":")
    ax.plot(an.east, an.north, color="#cc0000", lw=1.2, label="flown path")
    if len(an.trigger_en):
        ax.plot(an.trigger_en[:, 0], an.trigger_en[:, 1], "o", ms=2.5, color="#073763", label="camera shots")
    return save_map(fig, ax, title, path)


def _shade_lanes(ax, an: Analysis) -> None:
    on = an.on_lane.astype(int)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on, [0]])))
    for k, (i0, i1) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(
            an.t[i0], an.t[i1 - 1], color="#fff2a8", alpha=0.5, lw=0, label="on lane" if k == 0 else None
        )


def errors(an: Analysis, path: Path, title: str) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    rows = [
        (an.hud_t, an.err_v, "err_V [m/s]", "airspeed - reference"),
        (an.t, an.err_h, "err_h [m]", "altitude - reference"),
        (an.t, an.cte, "CTE [m]", "cross-track error"),
    ]
    for ax, (t, y, label, legend) in zip(axes, rows, strict=True):
        _shade_lanes(ax, an)
        ax.plot(t, y, lw=0.9, label=legend)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("vehicle time [s]")
    axes[0].set_title(title)
    return save(fig, path)


def commands(flight: Flight, path: Path, title: str) -> Path | None:
    act, hud = flight.actuators, flight.hud
    if not len(act.get("t", [])) and not len(hud.get("t", [])):
        return None
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    if len(act.get("t", [])):
        ax1.plot(act["t"], np.degrees(act["right"]), lw=0.8, label="right elevon")
        ax1.plot(act["t"], np.degrees(act["left"]), lw=0.8, label="left elevon")
        ax2.plot(act["t"], 100 * act["throttle"], lw=0.8, label="throttle command")
    elif len(hud.get("t", [])):
        ax2.plot(hud["t"], 100 * hud["throttle"], lw=0.8, label="throttle (VFR_HUD)")
    limit_deg = math.degrees(SURFACE_FULL_SCALE_RAD)
    for limit in (-limit_deg, limit_deg):
        ax1.axhline(
            limit, color="r", lw=0.6, ls="--", label=f"limit +-{limit_deg:g} deg" if limit > 0 else None
        )
    ax1.set_ylabel("surface [deg]")
    ax2.set_ylabel("throttle [%]")
    ax2.set_xlabel("vehicle time [s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    ax1.set_title(title)
    return save(fig, path)


def coverage_map(an: Analysis, path: Path, title: str) -> Path | None:
    cov = an.coverage
    if cov is None:
        return None
    fig, ax = plt.subplots(figsize=(9, 7))
    ny, nx = cov.counts.shape
    extent = (cov.origin[0], cov.origin[0] + nx * cov.cell_m, cov.origin[1], cov.origin[1] + ny * cov.cell_m)
    top = max(int(np.nanmax(cov.counts)) if np.isfinite(cov.counts).any() else 1, cov.k + 1)
    cmap = plt.get_cmap("viridis", top + 1)
    cmap.set_bad("white")
    im = ax.imshow(cov.counts, origin="lower", extent=extent, cmap=cmap, vmin=-0.5, vmax=top + 0.5)
    missing = np.where(cov.counts < cov.k, 1.0, np.nan)
    ax.imshow(missing, origin="lower", extent=extent, cmap=ListedColormap(["red"]), vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, label="images per cell")
    ax.plot([], [], "s", color="red", label=f"seen fewer than {cov.k} time(s), the plan's minimum")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_title(
        f"{title}\ncoverage {100 * cov.fraction:.2f} % at >= {cov.k} image(s), "
        f"{100 * cov.fraction_any:.2f} % seen at least once"
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.set_aspect("equal")
    return save(fig, path)
