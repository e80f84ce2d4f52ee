"""Q_lat(4,4) retune sweep: how the roll weight factor moves the delayed flight back toward SIL.

The measurement behind `cropwing compare`'s default ``--retune-phi``. For each factor F it designs the
TRMPC with the roll weight Q_lat(4,4) times F (`cropwing design --q-lat-phi F`) and flies the default
survey in-process with the board delay (``gcs.sil.run_sil(delay_ticks=...)``: the same DelayLine the
HIL delay proxy applies, so it flies the very trajectory of the HIL run, without processes), then
prints, against the undelayed SIL flight with the shipped design: the roll RMS on the lanes (deg),
coverage (%), lane CTE RMS (m), the same-tick gap (max, RMS, m) and the gap to the SIL path (max, m).

Usage: python benchmarks/retune_sweep.py [--delay 0.1] [--factors 0.1,0.25,0.5,1,2,5] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--delay", type=float, default=0.1, help="board delay, s (multiple of 0.05; default 0.1)")
    p.add_argument("--factors", default="0.1,0.25,0.35,0.5,0.7,1,1.5,2,5", help="comma-separated F")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = p.parse_args(argv)
    from autopilot.control.artifact import save
    from autopilot.control.design.build import design
    from gcs import mission_source
    from gcs.delay import ticks_for
    from gcs.report import analyse, extract
    from gcs.report.discrepancy import discrepancy, lane_roll_rms_deg, on_lane_at
    from gcs.sil import run_sil

    try:
        ticks = ticks_for(args.delay)
        factors = [float(f) for f in args.factors.split(",")]
    except ValueError as exc:
        print(f"retune_sweep: {exc}", file=sys.stderr)
        return 2
    source = mission_source.load(None, None)
    sil = run_sil(source.items)
    sil_flight = extract(sil.messages)
    sil_an = analyse(sil_flight, source.survey)
    rows = [
        {
            "factor": "SIL",
            "lane_roll_rms_deg": lane_roll_rms_deg(np.asarray(sil.t_usec) * 1e-6, sil.roll, sil_an),
            "coverage_pct": sil_an.summary["coverage_pct"],
            "cte_lane_rms_m": sil_an.summary["cte_lane_rms_m"],
        }
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for factor in factors:
            path = Path(tmp) / f"q{factor:g}.json"
            save(design("mh850", "default", factor), path)
            run = run_sil(source.items, delay_ticks=ticks, artifact=path)
            flight = extract(run.messages)
            an = analyse(flight, source.survey)
            truth = {u: (la, lo) for u, la, lo in zip(run.t_usec, run.lat, run.lon, strict=True)}
            gap = discrepancy(sil, truth, sil_an.origin)
            d = gap.summary(on_lane_at(gap, sil_an))
            rows.append(
                {
                    "factor": factor,
                    "complete": run.complete,
                    "lane_roll_rms_deg": lane_roll_rms_deg(np.asarray(run.t_usec) * 1e-6, run.roll, sil_an),
                    "coverage_pct": an.summary["coverage_pct"],
                    "cte_lane_rms_m": an.summary["cte_lane_rms_m"],
                    "gap_max_m": d.get("max_m"),
                    "gap_rms_m": d.get("rms_m"),
                    "path_max_m": d.get("path_max_m"),
                }
            )
            if not args.json:
                print(rows[-1], file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps({"delay_s": args.delay, "rows": rows}))
    else:
        print(f"SIL: {rows[0]}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
