"""`cropwing campaign --runs N`: a Monte Carlo campaign of the same survey under the paper's
disturbances with a different seed per run (so a different +-spread draw of V0, m, J and noise).

Each run is an in-process SIL flight (:mod:`gcs.sil`: the plant and the autopilot's core in one
process; `cropwing compare --hil-delay 0` shows it equals the MAVLink HIL flight tick for tick), run
in ``--jobs`` local worker processes or, with ``--scheduler tcp://HOST:PORT``, on a dask.distributed
cluster (each worker needs cropwing installed; the scheduler's workers decide the parallelism). Per-run
summaries and the aggregate go to ``campaign.json``; the
spread of the figures to ``campaign.png``.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import ExitStack
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from gcs import fly

FIGURES = (
    "cte_lane_rms_m",
    "cte_lane_max_m",
    "err_v_rms_mps",
    "err_h_rms_m",
    "coverage_pct",
    "max_surface_deg",
    "flight_time_s",
)


def _executor(stack: ExitStack, jobs: int, scheduler: str | None) -> Executor:
    """Local process pool, or a dask.distributed client's executor (closed with ``stack``)."""
    if scheduler is None:
        return stack.enter_context(ProcessPoolExecutor(max_workers=jobs))
    from distributed import Client

    client = stack.enter_context(Client(scheduler, timeout=5))
    return stack.enter_context(client.get_executor())


def one_run(items: list, survey, seed: int, settings: dict, budget_s: float) -> dict:
    """Fly one seed in-process and return its summary (with the seed)."""
    from gcs.report import analyse, extract
    from gcs.sil import run_sil

    sil = run_sil(items, seed=seed, max_sim_s=budget_s, **settings)
    summary = analyse(extract(sil.messages), survey).summary
    summary.pop("per_lane")
    return {"seed": seed, **summary}


def aggregate(runs: list[dict]) -> dict:
    """Median, 95th percentile, min and max of each figure over the runs that have it."""
    out: dict = {"runs": len(runs), "completed": sum(1 for r in runs if r["mission_complete"])}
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


def _plot(runs: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [
        ("cte_lane_rms_m", "CTE on lanes, RMS [m]"),
        ("cte_lane_max_m", "CTE on lanes, max [m]"),
        ("coverage_pct", "coverage [%]"),
        ("max_surface_deg", "largest surface deflection [deg]"),
    ]
    fig, axes = plt.subplots(1, len(shown), figsize=(14, 3.8))
    for ax, (key, label) in zip(axes, shown, strict=True):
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
    fig.suptitle("Monte Carlo campaign: paper disturbances, one +-spread draw per seed")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str]) -> int:
    p = fly.parser()
    p.prog = "cropwing campaign"
    p.description = __doc__.split("\n\n")[0].replace("\n", " ")
    p.add_argument("--runs", required=True, metavar="N", help="number of flights (seeds SEED .. SEED+N-1)")
    p.add_argument("--jobs", default="1", metavar="J", help="local worker processes (default 1)")
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on this dask.distributed scheduler instead of local processes",
    )
    args = p.parse_args(argv)
    console = Console(stderr=True)
    try:
        s = fly.settings_from(args, time.localtime())
        runs, jobs = int(args.runs), int(args.jobs)
        if runs < 1 or jobs < 1:
            raise ValueError
    except fly.BadInput as exc:
        print(f"cropwing campaign: {exc}", file=sys.stderr)
        return 2
    except ValueError:
        print(
            f"cropwing campaign: --runs {args.runs!r} and --jobs {args.jobs!r} must be positive integers",
            file=sys.stderr,
        )
        return 2
    if not args.out:
        s.out = Path("flights") / time.strftime("campaign-%Y%m%d-%H%M%S", time.localtime())
    source = fly.load_source("cropwing campaign", s)
    if source is None:
        return 2
    fly.terminate_on_sigterm()
    s.out.mkdir(parents=True, exist_ok=True)
    budget = fly.BUDGET_FACTOR * source.estimated_time_s + fly.BUDGET_MARGIN_S
    settings = {
        "controller": s.controller,
        "airframe": s.airframe,
        "disturbance": s.disturbance,
        "spread": s.spread,
        "wind": s.wind,
        "turbulence": s.turbulence,
        "sets": dict((k, float(v)) for k, _, v in (i.partition("=") for i in s.extra_params)),
    }
    results: list[dict] = []
    start = time.monotonic()
    columns = [TextColumn("[bold]campaign"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with ExitStack() as stack:
        try:
            pool = _executor(stack, jobs, args.scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            print(f"cropwing campaign: cannot reach scheduler {args.scheduler!r}: {exc}", file=sys.stderr)
            return 1
        progress = stack.enter_context(Progress(*columns, console=console))
        task = progress.add_task("campaign", total=runs)
        futures = [
            pool.submit(one_run, source.items, source.survey, s.seed + i, settings, budget)
            for i in range(runs)
        ]
        for future in as_completed(futures):
            results.append(future.result())
            progress.advance(task)
    results.sort(key=lambda r: r["seed"])
    result = {
        "aggregate": aggregate(results),
        "wall_time_s": round(time.monotonic() - start, 2),
        "plot": str(_plot(results, s.out / "campaign.png")),
        "out": str(s.out),
        "runs": results,
    }
    (s.out / "campaign.json").write_text(json.dumps(result, indent=1))
    if s.json:
        print(json.dumps(result))
    else:
        console.print_json(json.dumps(result["aggregate"]))
        console.print(f"campaign written to {s.out}")
    return 0 if result["aggregate"]["completed"] == runs else 1
