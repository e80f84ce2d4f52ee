"""`cropwing compare`: the same mission flown SIL (in-process, no MAVLink transport) and HIL (sim and
autopilot processes over the MAVLink HIL link with an emulated board delay, ``--hil-delay``), the
trajectories overlaid and their discrepancy reported (the paper's Fig. 5 and 7).

SIL imports the plant and the autopilot's pure core (see :mod:`gcs.sil`). Both runs start the
mission on the first tick and are clocked by the plant, so they are compared tick by tick on the
plant's ground truth (HIL: the plant-link tlog). With ``--hil-delay 0`` the two are identical.

The retune (the paper's Q_lat(4,4), ``--retune-phi F``): a third run flies HIL at the same delay
with a lateral TRMPC designed with the roll weight Q_lat(4,4) times F (`cropwing design --q-lat-phi
F`, flown with `cropwing autopilot --artifact`). The delay adds phase lag to the roll loop: n board
ticks of dead time cost omega * n * 0.05 rad of phase at the loop's crossover, so a roll loop with
ample margin in SIL rings in HIL (0.1 s: lane roll RMS ~8 deg against ~1 deg in SIL, and the
tilted camera footprints lose a quarter of the coverage). The roll weight sets how hard the MPC
drives phi to its reference: a larger Q_lat(4,4) raises the roll gain of K_lqr (and P), a faster
loop with less delay margin, which measures worse here; a smaller one lowers the crossover, where
the same dead time costs less phase, so the delayed roll loop is damped again. The default F is the
one measured best over F = 0.1 ... 50 on the default survey at 0.1 s (lane roll RMS and coverage
closest to SIL). The position discrepancy is reported both tick by tick (which also counts an
along-track lead or lag that builds up over the mission) and against the SIL path (nearest point,
the overlap the paper's figures show).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from rich.console import Console

from gcs import fly
from gcs.delay import ticks_for
from gcs.report import analyse, extract, survey_file, write_report
from gcs.report.geometry import to_en
from gcs.report.table import ROWS
from gcs.tlog import read_tlog

#: factor on Q_lat(4,4) of the retuned HIL run: measured best (0.1 s delay, default survey) over
#: 0.1, 0.25, 0.35, 0.5, 0.7, 1.5, 2, 5, 10, 20, 50 by lane roll RMS and coverage against SIL
#: (benchmarks/retune_sweep.py prints them)
DEFAULT_RETUNE_PHI = 0.25


@dataclass
class Discrepancy:
    """Per common tick: time (s), SIL and HIL east/north (m from home), their distance (m)."""

    t: np.ndarray
    sil_en: np.ndarray
    hil_en: np.ndarray
    distance: np.ndarray

    def summary(self, on_lane: np.ndarray) -> dict:
        if not len(self.t):
            return {"ticks": 0}
        i = int(np.argmax(self.distance))
        lanes, turns = self.distance[on_lane], self.distance[~on_lane]

        def rms(x):
            return round(float(np.sqrt(np.mean(x**2))), 4) if len(x) else None

        return {
            "ticks": int(len(self.t)),
            "max_m": round(float(self.distance[i]), 4),
            "rms_m": rms(self.distance),
            "at_time_s": round(float(self.t[i]), 2),
            "at_east_m": round(float(self.sil_en[i, 0]), 1),
            "at_north_m": round(float(self.sil_en[i, 1]), 1),
            "at_lane": bool(on_lane[i]),
            "lane_rms_m": rms(lanes),
            "turn_rms_m": rms(turns),
            "path_max_m": round(float(self.path_distance.max()), 4),
            "path_rms_m": rms(self.path_distance),
        }

    @property
    def path_distance(self) -> np.ndarray:
        """Per HIL tick: distance (m) to the nearest SIL tick's position, whatever its time."""
        from scipy.spatial import cKDTree

        return cKDTree(self.sil_en).query(self.hil_en)[0]


def hil_truth(plant_tlog: Path) -> dict[int, tuple[float, float, float]]:
    """time_usec -> (lat, lon) deg and roll rad of each tick's HIL_STATE_QUATERNION (first copy of
    re-sent ticks)."""
    from autopilot.estimator import quat_to_euler

    out: dict[int, tuple[float, float, float]] = {}
    for msg in read_tlog(plant_tlog):
        if msg.get_type() == "HIL_STATE_QUATERNION" and msg.time_usec not in out:
            out[msg.time_usec] = (
                msg.lat * 1e-7,
                msg.lon * 1e-7,
                quat_to_euler(tuple(msg.attitude_quaternion))[0],
            )
    return out


def discrepancy(sil, hil: dict[int, tuple], origin) -> Discrepancy:
    """Tick-by-tick distance between the SIL record and the HIL truth (common ticks only)."""
    rows = [
        (u, la, lo, *hil[u][:2]) for u, la, lo in zip(sil.t_usec, sil.lat, sil.lon, strict=True) if u in hil
    ]
    if not rows:
        empty = np.zeros((0, 2))
        return Discrepancy(np.zeros(0), empty, empty, np.zeros(0))
    a = np.array(rows, dtype=float)
    se, sn = to_en(a[:, 1], a[:, 2], origin)
    he, hn = to_en(a[:, 3], a[:, 4], origin)
    sil_en, hil_en = np.column_stack([se, sn]), np.column_stack([he, hn])
    return Discrepancy(a[:, 0] * 1e-6, sil_en, hil_en, np.hypot(se - he, sn - hn))


def on_lane_at(d: Discrepancy, sil_an) -> np.ndarray:
    """Per discrepancy tick: whether SIL is on a lane then."""
    if not len(d.t):
        return np.zeros(0, dtype=bool)
    return np.interp(d.t, sil_an.t, sil_an.on_lane.astype(float), left=0, right=0) > 0.5


def lane_roll_rms_deg(t_s, roll_rad, an) -> float | None:
    """RMS of the true roll angle (deg) over the ticks (time s, roll rad) that fall in the lane phases
    of the analysis ``an``, where SIL holds the wings level: the delayed roll loop's ringing."""
    t, roll = np.asarray(t_s, dtype=float), np.asarray(roll_rad, dtype=float)
    if not len(t) or not len(an.t):
        return None
    on = np.interp(t, an.t, an.on_lane.astype(float), left=0, right=0) > 0.5
    return round(float(np.degrees(np.sqrt(np.mean(roll[on] ** 2)))), 3) if on.any() else None


@dataclass
class HilRun:
    """One HIL flight of the comparison: its key and label, analysis summary, lane roll RMS (deg), its
    discrepancy to SIL (per tick and summarised), and its true roll (rad) per tick (time s)."""

    key: str
    label: str
    summary: dict
    roll_deg: float | None
    d: Discrepancy
    d_summary: dict
    t_s: np.ndarray
    roll_rad: np.ndarray


#: plot style per HIL run key: colour, line style
STYLE = {"hil": ("#cc0000", "-."), "hil_retuned": ("#1f9e3a", "-")}


def _plots(out: Path, runs: list[HilRun], an, sil, delay_s: float) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=(9.5, 7.5))
    if an.field_en is not None:
        ax.add_patch(
            Polygon(an.field_en, closed=True, facecolor="#d9ead3", edgecolor="#38761d", label="field")
        )
    for i, leg in enumerate(lane for lane in an.legs if lane.is_lane):
        ax.plot(
            [leg.a[0], leg.b[0]],
            [leg.a[1], leg.b[1]],
            "--",
            color="#b45f06",
            lw=1,
            label="lane" if i == 0 else None,
        )
    sil_en = runs[0].d.sil_en
    ax.plot(sil_en[:, 0], sil_en[:, 1], color="#1155cc", lw=1.6, label="SIL (in-process)")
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
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_title(f"SIL vs HIL trajectories (ground truth), board delay {delay_s:g} s")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    traj = out / "compare_trajectories.png"
    fig.savefig(traj, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 4))
    for run in runs:
        colour, ls = STYLE[run.key]
        ax.plot(run.d.t, run.d.distance, lw=0.9, color=colour, label=f"|SIL - {run.label}|")
    gap = _save_time_plot(
        fig,
        ax,
        "horizontal distance, same tick [m]",
        f"SIL vs HIL discrepancy, board delay {delay_s:g} s",
        "upper left",
        out / "compare_discrepancy.png",
    )

    # the mechanism: the delayed roll loop rings on the lanes, the retune damps it
    fig, ax = plt.subplots(figsize=(10, 4))
    sil_t = np.asarray(sil.t_usec, dtype=float) * 1e-6
    ax.plot(sil_t, np.degrees(sil.roll), color="#1155cc", lw=1.2, label="SIL (in-process)")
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
    import matplotlib.pyplot as plt

    ax.set_xlabel("sim time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc=legend_loc, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def retune_factor(text: str) -> float | None:
    """``--retune-phi``: a positive factor, or None for 0 / none (no retuned run); ValueError otherwise."""
    if text.strip().lower() in ("0", "none"):
        return None
    try:
        factor = float(text)
    except ValueError:
        factor = float("nan")
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"--retune-phi {text!r} must be a positive factor, or 0 / none")
    return factor


def _table(console: Console, title: str, sil_summary: dict, sil_roll, runs: list[HilRun]) -> None:
    from rich.table import Table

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


def main(argv: list[str]) -> int:
    p = fly.parser()
    p.prog = "cropwing compare"
    p.description = __doc__.split("\n\n")[0].replace("\n", " ")
    p.add_argument(
        "--hil-delay",
        default="0.1",
        metavar="S",
        help="emulated board delay on the HIL link, a multiple of 0.05 s (default 0.1)",
    )
    p.add_argument(
        "--retune-phi",
        default=repr(DEFAULT_RETUNE_PHI),
        metavar="FACTOR",
        help="also fly HIL with the roll weight Q_lat(4,4) times FACTOR (the paper's retune; default "
        f"{DEFAULT_RETUNE_PHI:g}, measured); 0 or none: no retuned run",
    )
    args = p.parse_args(argv)
    console = Console(stderr=True)
    try:
        s = fly.settings_from(args, time.localtime())
        s.hil_delay_s = float(args.hil_delay)
        ticks_for(s.hil_delay_s)
        factor = retune_factor(args.retune_phi)
        if factor is not None and s.controller == "pid":
            raise ValueError(
                f"--retune-phi {args.retune_phi} retunes the MPC/LQR design, which "
                "--controller pid does not fly (add --retune-phi none)"
            )
    except (fly.BadInput, ValueError) as exc:
        print(f"cropwing compare: {exc}", file=sys.stderr)
        return 2
    if not args.out:
        s.out = Path("flights") / time.strftime("compare-%Y%m%d-%H%M%S", time.localtime())
    from gcs import mission_source
    from gcs.sil import run_sil

    source = fly.load_source("cropwing compare", s)
    if source is None:
        return 2
    fly.terminate_on_sigterm()
    out = s.out
    out.mkdir(parents=True, exist_ok=True)
    result = {"hil_delay_s": s.hil_delay_s, "retune_phi": factor}
    flights = [("hil", f"HIL (MAVLink, board delay {s.hil_delay_s:g} s)", s)]
    if factor is not None:
        # designed before anything flies, so a design that fails costs no flight
        from autopilot.control.artifact import save
        from autopilot.control.design.build import design
        from autopilot.control.design.sets import DesignError

        try:
            art = design(s.airframe, s.weights or "default", factor)
        except (DesignError, ValueError) as exc:
            print(f"cropwing compare: --retune-phi {factor:g}: {exc}", file=sys.stderr)
            return 2
        retuned = replace(s, artifact=out / "retuned-artifact.json")
        save(art, retuned.artifact)
        result["retune"] = {
            "q_lat_phi": factor,
            "artifact": str(retuned.artifact),
            "input_hash": art.input_hash,
            "Q_lat_diag": np.diag(art.lat.q).tolist(),
            "K_lqr_lat": art.lat.k_lqr.tolist(),
        }
        flights.append(("hil_retuned", f"HIL retuned (Q_lat(4,4) x {factor:g})", retuned))
    mission_source.write_plan_files(source, out)
    survey_file.write(out / survey_file.NAME, source.survey, source.swath_width_m)
    budget = fly.BUDGET_FACTOR * source.estimated_time_s + fly.BUDGET_MARGIN_S
    sets = dict(_param(item) for item in s.extra_params)
    with console.status("SIL: flying in-process"):
        t0 = time.monotonic()
        sil = run_sil(
            source.items,
            seed=s.seed,
            controller=s.controller,
            sets=sets,
            airframe=s.airframe,
            disturbance=s.disturbance,
            spread=s.spread,
            wind=s.wind,
            turbulence=s.turbulence,
            max_sim_s=budget,
        )
        sil_wall = time.monotonic() - t0
    sil_flight = extract(sil.messages)
    sil_an = analyse(sil_flight, source.survey)
    write_report(out / "sil", sil_flight, sil_an, "SIL", source.swath_width_m)
    runs = []
    for key, label, settings in flights:
        folder = out / key.replace("_", "-")
        try:
            run = fly.run_flight(
                settings, source.items, folder, console, source.estimated_time_s, label=label
            )
        except KeyboardInterrupt:
            print("cropwing compare: interrupted; sim and autopilot stopped", file=sys.stderr)
            return 1
        if run.error:
            print(f"cropwing compare: {label}: {run.error} (logs in {folder})", file=sys.stderr)
            return 1
        flight = extract(run.messages)
        an = analyse(flight, source.survey)
        write_report(folder, flight, an, label, source.swath_width_m)
        runs.append(_hil_run(key, label, folder, an, sil, sil_an, run.wall_s))
    sil_roll = lane_roll_rms_deg(np.asarray(sil.t_usec) * 1e-6, sil.roll, sil_an)
    result["sil"] = {**sil_an.summary, "lane_roll_rms_deg": sil_roll, "wall_time_s": round(sil_wall, 2)}
    for r in runs:
        result[r.key] = r.summary
        result["discrepancy" + r.key[3:]] = r.d_summary
    result["plots"] = _plots(out, runs, sil_an, sil, s.hil_delay_s)
    result["out"] = str(out)
    (out / "compare.json").write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        tail = f", retuned: Q_lat(4,4) x {factor:g}" if factor is not None else ""
        _table(console, f"SIL vs HIL, board delay {s.hil_delay_s:g} s{tail}", result["sil"], sil_roll, runs)
        console.print(f"report written to {out}")
    return 0 if sil.complete and all(r.summary["mission_complete"] for r in runs) else 1


def _hil_run(key, label, folder: Path, an, sil, sil_an, wall_s) -> HilRun:
    """Analyse one HIL flight (its plant-link tlog in ``folder``) against SIL."""
    truth = hil_truth(folder / "plant.tlog")
    d = discrepancy(sil, truth, sil_an.origin)
    usec = sorted(truth)
    t_s, roll = np.array(usec, dtype=float) * 1e-6, np.array([truth[u][2] for u in usec])
    # SIL's lane phases for every run: HIL's come from UDP telemetry, whose sampling varies run to run
    lane_roll = lane_roll_rms_deg(t_s, roll, sil_an)
    summary = {**an.summary, "lane_roll_rms_deg": lane_roll, "wall_time_s": round(wall_s, 2)}
    return HilRun(key, label, summary, lane_roll, d, d.summary(on_lane_at(d, sil_an)), t_s, roll)


def _param(item: str) -> tuple[str, float]:
    name, _, value = item.partition("=")
    return name, float(value)
