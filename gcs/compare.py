"""`cropwing compare`: the same mission flown SIL (in-process, no MAVLink transport) and HIL (sim and
autopilot processes over the MAVLink HIL link with an emulated board delay, ``--hil-delay``), the
trajectories overlaid and their discrepancy reported (the paper's Fig. 5 and 7).

SIL runs the plant and the autopilot's core in this process (see :mod:`gcs.sil`). Both runs start
the mission on the first tick and are clocked by the plant, so they are compared tick by tick on the
plant's ground truth (HIL: the plant-link tlog). With ``--hil-delay 0`` the two are identical.

The retune (the paper's Q_lat(4,4), ``--retune-phi F``): a third run flies HIL at the same delay
with a lateral TRMPC designed with the roll weight Q_lat(4,4) times F (`cropwing design --q-lat-phi
F`, flown with `cropwing autopilot --artifact`). A board delay of n ticks costs omega * n * 0.05 rad
of phase at the roll loop's crossover omega; the roll weight sets that crossover (a smaller
Q_lat(4,4) lowers it, where the same dead time costs less phase). The position discrepancy is
reported both tick by tick (which also counts an along-track lead or lag that builds up over the
mission) and against the SIL path (nearest point, the overlap the paper's figures show).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from rich.console import Console

from gcs.delay import ticks_for
from gcs.inputs import BadInput, number
from gcs.report.compare_plots import compare_figures
from gcs.report.discrepancy import compare_run, lane_roll_rms_deg, plant_truth
from gcs.report.table import print_comparison
from gcs.runner import session
from gcs.runner.hil import budget_s, run_flight
from gcs.runner.in_process import fly_in_process
from gcs.runner.settings import Settings, parser, settings_from
from gcs.tlog import read_tlog

PROG = "cropwing compare"
#: factor on Q_lat(4,4) of the retuned HIL run (benchmarks/retune_sweep.py compares candidates on
#: the default survey at 0.1 s board delay by lane roll RMS and coverage against SIL: on the design
#: with the measured W, 0.5 gives 1.8 deg and 98.6 % against SIL's 0.9 deg and 99.8 %; 0.25 and
#: 0.35 give 5.6 and 3.0 deg, 0.7 and 1 (no retune) ring at 6.5-7.8 deg and cover 79-81 %)
DEFAULT_RETUNE_PHI = 0.5


def retune_factor(text: str) -> float | None:
    """``--retune-phi``: a positive factor, or None for 0 / none (no retuned run); BadInput otherwise."""
    if text.strip().lower() in ("0", "none"):
        return None
    try:
        factor = float(text)
    except ValueError:
        factor = float("nan")
    if not (np.isfinite(factor) and factor > 0):
        raise BadInput(f"--retune-phi {text!r} must be a positive factor, or 0 / none")
    return factor


def _retuned(s: Settings, factor: float, out: Path) -> tuple[Settings, dict]:
    """Settings flying a lateral design with Q_lat(4,4) x ``factor`` (saved into ``out``), and what to
    report about that design; BadInput if the design fails."""
    from autopilot.control.artifact import save
    from autopilot.control.design.build import design
    from autopilot.control.design.sets import DesignError

    try:
        art = design(s.airframe, s.weights or "default", factor)
    except (DesignError, ValueError) as exc:
        raise BadInput(f"--retune-phi {factor:g}: {exc}") from None
    retuned = replace(s, artifact=out / "retuned-artifact.json")
    save(art, retuned.artifact)
    return retuned, {
        "q_lat_phi": factor,
        "artifact": str(retuned.artifact),
        "input_hash": art.input_hash,
        "Q_lat_diag": np.diag(art.lat.q).tolist(),
        "K_lqr_lat": art.lat.k_lqr.tolist(),
    }


def main(argv: list[str]) -> int:
    p = parser(PROG, __doc__.split("\n\n")[0].replace("\n", " "))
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
        f"{DEFAULT_RETUNE_PHI:g}); 0 or none: no retuned run",
    )
    args = p.parse_args(argv)
    console = Console(stderr=True)

    def checked() -> Settings:
        s = settings_from(args, time.localtime(), "compare")
        s.hil_delay_s = number(args.hil_delay, "--hil-delay")
        try:
            ticks_for(s.hil_delay_s)
        except ValueError as exc:  # no multiple of the board period; the message names --hil-delay
            raise BadInput(str(exc)) from None
        if retune_factor(args.retune_phi) is not None and s.controller == "pid":
            raise BadInput(
                f"--retune-phi {args.retune_phi} retunes the MPC/LQR design, which "
                "--controller pid does not fly (add --retune-phi none)"
            )
        return s

    started = session.start(PROG, checked)
    if started is None:
        return 2
    s, source = started
    factor = retune_factor(args.retune_phi)
    out = s.out
    out.mkdir(parents=True, exist_ok=True)
    result: dict = {"hil_delay_s": s.hil_delay_s, "retune_phi": factor}
    flights = [("hil", f"HIL (MAVLink, board delay {s.hil_delay_s:g} s)", s)]
    if factor is not None:
        # designed before anything flies, so a design that fails costs no flight
        try:
            retuned, result["retune"] = _retuned(s, factor, out)
        except BadInput as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return 2
        flights.append(("hil_retuned", f"HIL retuned (Q_lat(4,4) x {factor:g})", retuned))
    session.write_mission_files(source, out)
    with console.status("SIL: flying in-process"):
        t0 = time.monotonic()
        sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
        sil_wall = time.monotonic() - t0
    sil_an = session.summarise(sil.messages, source, out / "sil", "SIL").analysis
    runs = []
    for key, label, settings in flights:
        folder = out / key.replace("_", "-")
        try:
            run = run_flight(settings, source.items, folder, console, source.estimated_time_s, label=label)
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted; sim and autopilot stopped", file=sys.stderr)
            return 1
        flown = None if run.error else session.summarise(run.messages, source, folder, label)
        if flown is None:
            print(f"{PROG}: {label}: {run.error or 'no telemetry'} (logs in {folder})", file=sys.stderr)
            return 1
        truth = plant_truth(read_tlog(folder / "plant.tlog"))
        runs.append(compare_run(key, label, truth, flown.analysis, sil, sil_an, run.wall_s))
    sil_roll = lane_roll_rms_deg(np.asarray(sil.t_usec) * 1e-6, sil.roll, sil_an)
    result["sil"] = {**sil_an.summary, "lane_roll_rms_deg": sil_roll, "wall_time_s": round(sil_wall, 2)}
    for r in runs:
        result[r.key] = r.summary
        result["discrepancy" + r.key[3:]] = r.d_summary
    result["plots"] = compare_figures(out, runs, sil_an, sil, s.hil_delay_s)
    result["out"] = str(out)
    (out / "compare.json").write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        tail = f", retuned: Q_lat(4,4) x {factor:g}" if factor is not None else ""
        title = f"SIL vs HIL, board delay {s.hil_delay_s:g} s{tail}"
        print_comparison(console, title, result["sil"], sil_roll, runs)
        console.print(f"report written to {out}")
    return 0 if sil.complete and all(r.summary["mission_complete"] for r in runs) else 1
