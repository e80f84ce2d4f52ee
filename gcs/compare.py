"""`cropwing compare`: the same mission flown SIL (in-process, no MAVLink transport) and HIL (sim and
autopilot processes over the MAVLink HIL link with an emulated board delay, ``--hil-delay``), the
trajectories overlaid and their discrepancy reported (the paper's Fig. 5 and 7).

SIL imports the plant and the autopilot's pure core (see :mod:`gcs.sil`). Both runs start the
mission on the first tick and are clocked by the plant, so they are compared tick by tick on the
plant's ground truth (HIL: the plant-link tlog). With ``--hil-delay 0`` the two are identical.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console

from gcs import fly
from gcs.delay import ticks_for
from gcs.report import analyse, extract, survey_file, write_report
from gcs.report.geometry import to_en
from gcs.report.table import print_summary
from gcs.tlog import read_tlog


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
        }


def hil_truth(plant_tlog: Path) -> dict[int, tuple[float, float]]:
    """time_usec -> (lat, lon) deg of each tick's HIL_STATE_QUATERNION (first copy of re-sent ticks)."""
    out: dict[int, tuple[float, float]] = {}
    for msg in read_tlog(plant_tlog):
        if msg.get_type() == "HIL_STATE_QUATERNION" and msg.time_usec not in out:
            out[msg.time_usec] = (msg.lat * 1e-7, msg.lon * 1e-7)
    return out


def discrepancy(sil, hil: dict[int, tuple[float, float]], origin) -> Discrepancy:
    """Tick-by-tick distance between the SIL record and the HIL truth (common ticks only)."""
    rows = [(u, la, lo, *hil[u]) for u, la, lo in zip(sil.t_usec, sil.lat, sil.lon, strict=True) if u in hil]
    if not rows:
        empty = np.zeros((0, 2))
        return Discrepancy(np.zeros(0), empty, empty, np.zeros(0))
    a = np.array(rows, dtype=float)
    se, sn = to_en(a[:, 1], a[:, 2], origin)
    he, hn = to_en(a[:, 3], a[:, 4], origin)
    sil_en, hil_en = np.column_stack([se, sn]), np.column_stack([he, hn])
    return Discrepancy(a[:, 0] * 1e-6, sil_en, hil_en, np.hypot(se - he, sn - hn))


def _plots(out: Path, d: Discrepancy, an, delay_s: float) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=(9, 7.5))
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
    ax.plot(d.sil_en[:, 0], d.sil_en[:, 1], color="#1155cc", lw=1.3, label="SIL (in-process)")
    ax.plot(
        d.hil_en[:, 0],
        d.hil_en[:, 1],
        color="#cc0000",
        lw=1.0,
        ls="-.",
        label=f"HIL (MAVLink, board delay {delay_s:g} s)",
    )
    if len(d.t):
        i = int(np.argmax(d.distance))
        ax.plot(*d.sil_en[i], "ko", ms=6, label=f"largest gap {d.distance[i]:.2f} m at t = {d.t[i]:.1f} s")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east of home [m]")
    ax.set_ylabel("north of home [m]")
    ax.set_title("SIL vs HIL trajectories (ground truth)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    traj = out / "compare_trajectories.png"
    fig.savefig(traj, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(d.t, d.distance, lw=0.9, label="|SIL - HIL| horizontal distance")
    ax.set_xlabel("sim time [s]")
    ax.set_ylabel("discrepancy [m]")
    ax.set_title(f"SIL vs HIL discrepancy, board delay {delay_s:g} s")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    gap = out / "compare_discrepancy.png"
    fig.savefig(gap, dpi=120)
    plt.close(fig)
    return [str(traj), str(gap)]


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
    args = p.parse_args(argv)
    console = Console(stderr=True)
    try:
        s = fly.settings_from(args, time.localtime())
        s.hil_delay_s = float(args.hil_delay)
        ticks_for(s.hil_delay_s)
    except (fly.BadInput, ValueError) as exc:
        print(f"cropwing compare: {exc}", file=sys.stderr)
        return 2
    if not args.out:
        s.out = Path("flights") / time.strftime("compare-%Y%m%d-%H%M%S", time.localtime())
    from gcs import mission_source
    from gcs.planning.errors import PlanningError
    from gcs.sil import run_sil

    try:
        source = mission_source.load(s.target, s.scenario)
    except PlanningError as exc:
        print(f"cropwing compare: {exc}", file=sys.stderr)
        return 2
    fly.terminate_on_sigterm()
    out = s.out
    out.mkdir(parents=True, exist_ok=True)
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
    try:
        run = fly.run_flight(s, source.items, out / "hil", console, source.estimated_time_s, label="HIL")
    except KeyboardInterrupt:
        print("cropwing compare: interrupted; sim and autopilot stopped", file=sys.stderr)
        return 1
    if run.error:
        print(f"cropwing compare: HIL: {run.error} (logs in {out / 'hil'})", file=sys.stderr)
        return 1
    hil_flight = extract(run.messages)
    hil_an = analyse(hil_flight, source.survey)
    write_report(out / "hil", hil_flight, hil_an, f"HIL, delay {s.hil_delay_s:g} s", source.swath_width_m)
    d = discrepancy(sil, hil_truth(out / "hil" / "plant.tlog"), sil_an.origin)
    lane_at = (
        np.interp(d.t, sil_an.t, sil_an.on_lane.astype(float), left=0, right=0) > 0.5
        if len(d.t)
        else np.zeros(0, dtype=bool)
    )
    result = {
        "hil_delay_s": s.hil_delay_s,
        "discrepancy": d.summary(lane_at),
        "sil": {**sil_an.summary, "wall_time_s": round(sil_wall, 2)},
        "hil": {**hil_an.summary, "wall_time_s": round(run.wall_s, 2)},
        "plots": _plots(out, d, sil_an, s.hil_delay_s),
        "out": str(out),
    }
    (out / "compare.json").write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        print_summary(sil_an.summary, "SIL")
        print_summary(hil_an.summary, f"HIL (board delay {s.hil_delay_s:g} s)")
        console.print(f"SIL vs HIL discrepancy: {json.dumps(result['discrepancy'])}")
        console.print(f"report written to {out}")
    return 0 if sil.complete and hil_an.summary["mission_complete"] else 1


def _param(item: str) -> tuple[str, float]:
    name, _, value = item.partition("=")
    return name, float(value)
