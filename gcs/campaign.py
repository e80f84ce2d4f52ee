"""`cropwing campaign --runs N`: a Monte Carlo campaign of the same survey under the paper's
disturbances with a different seed per run (so a different +-spread draw of V0, m, J and noise).

Each run is an in-process SIL flight (:mod:`gcs.runner.in_process`: the plant and the autopilot's
core in one process; `cropwing compare --hil-delay 0` shows it equals the MAVLink HIL flight tick
for tick), run in ``--jobs`` local worker processes or, with ``--scheduler tcp://HOST:PORT``, on a
dask.distributed cluster (each worker needs cropwing installed; the scheduler's workers decide the
parallelism). Per-run summaries and the aggregate go to ``campaign.json``; the spread of the figures
to ``campaign.png``.

``--controllers trmpc-mayne,pid,...`` (or ``all``: every TRMPC variant, the PID and the LQR) flies
each of them on the same seeds: ``controllers`` in the result holds one aggregate per controller
(tube containment per axis, X and U violations and QP fallbacks, measured by each controller the
same way; gcs.report.tube), drawn side by side in ``controllers.png``. Without it the one
``--controller`` / ``--variant`` flies.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import ExitStack
from dataclasses import replace

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from autopilot.control.registry import CONTROLLERS, VARIANTS
from gcs.inputs import BadInput
from gcs.report.campaign import aggregate, controller_figures, histograms
from gcs.runner import session
from gcs.runner.hil import budget_s
from gcs.runner.settings import Settings, parser, settings_from

PROG = "cropwing campaign"


def _executor(stack: ExitStack, jobs: int, scheduler: str | None) -> Executor:
    """Local process pool, or a dask.distributed client's executor (closed with ``stack``)."""
    if scheduler is None:
        return stack.enter_context(ProcessPoolExecutor(max_workers=jobs))
    from distributed import Client

    client = stack.enter_context(Client(scheduler, timeout=5))
    return stack.enter_context(client.get_executor())


def one_run(items: list, survey, seed: int, s: Settings, max_sim_s: float) -> dict:
    """Fly one seed in-process with ``s`` and return its summary (with the seed and the crash, if any;
    without per-lane rows)."""
    from gcs.report import analyse, extract
    from gcs.runner.crash import find_crash
    from gcs.runner.in_process import fly_in_process

    sil = fly_in_process(s, items, max_sim_s, seed=seed)
    summary = analyse(extract(sil.messages), survey).summary
    summary.pop("per_lane")
    crash = find_crash(sil.messages)
    return {"seed": seed, **summary, "crashed": crash.as_dict() if crash else None}


def controller_list(text: str | None, s: Settings) -> list[tuple[str, Settings]]:
    """(label, settings) per controller to fly: ``text`` a comma list of ``trmpc-<variant>``,
    ``trmpc``, ``pid``, ``lqr`` or ``all``; None: the one ``s`` names. BadInput naming a bad entry."""
    if text is None:
        label = s.controller if s.controller != "trmpc" or s.variant is None else f"trmpc-{s.variant}"
        return [(label, s)]
    names = [n.strip() for n in text.split(",") if n.strip()]
    if names == ["all"]:
        names = [f"trmpc-{v}" for v in VARIANTS.names] + [c for c in CONTROLLERS.names if c != "trmpc"]
    out: list[tuple[str, Settings]] = []
    for name in names:
        kind, _, variant = name.partition("-")
        if kind not in CONTROLLERS.names or (variant and (kind != "trmpc" or variant not in VARIANTS.names)):
            known = [f"trmpc-{v}" for v in VARIANTS.names] + list(CONTROLLERS.names) + ["all"]
            raise BadInput(f"--controllers entry {name!r} is not one of {', '.join(known)}")
        if name in (label for label, _ in out):
            raise BadInput(f"--controllers names {name!r} twice")
        out.append((name, replace(s, controller=kind, variant=variant or s.variant)))
    if not out:
        raise BadInput(f"--controllers {text!r} names no controller")
    return out


def _runs_and_jobs(args) -> tuple[int, int]:
    """``--runs`` and ``--jobs`` as positive integers; BadInput naming both otherwise."""
    try:
        runs, jobs = int(args.runs), int(args.jobs)
    except ValueError:
        runs = jobs = 0
    if runs < 1 or jobs < 1:
        raise BadInput(f"--runs {args.runs!r} and --jobs {args.jobs!r} must be positive integers")
    return runs, jobs


def main(argv: list[str]) -> int:
    p = parser(PROG, __doc__.split("\n\n")[0].replace("\n", " "))
    p.add_argument("--runs", required=True, metavar="N", help="number of flights (seeds SEED .. SEED+N-1)")
    p.add_argument("--jobs", default="1", metavar="J", help="local worker processes (default 1)")
    p.add_argument(
        "--controllers",
        metavar="LIST",
        help="fly each of these on the same seeds: comma list of trmpc-<variant>, trmpc, pid, lqr, "
        "or all (every variant, pid and lqr); default the one --controller / --variant",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on this dask.distributed scheduler instead of local processes",
    )
    args = p.parse_args(argv)
    console = Console(stderr=True)

    def checked() -> Settings:
        s = settings_from(args, time.localtime(), "campaign")
        _runs_and_jobs(args)
        controller_list(args.controllers, s)
        return s

    started = session.start(PROG, checked)
    if started is None:
        return 2
    s, source = started
    runs, jobs = _runs_and_jobs(args)
    flown = controller_list(args.controllers, s)
    s.out.mkdir(parents=True, exist_ok=True)
    budget = budget_s(source.estimated_time_s)
    results: list[dict] = []
    start = time.monotonic()
    columns = [TextColumn("[bold]campaign"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with ExitStack() as stack:
        try:
            pool = _executor(stack, jobs, args.scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            print(f"{PROG}: cannot reach scheduler {args.scheduler!r}: {exc}", file=sys.stderr)
            return 1
        progress = stack.enter_context(Progress(*columns, console=console))
        task = progress.add_task("campaign", total=runs * len(flown))
        futures = {
            pool.submit(one_run, source.items, source.survey, s.seed + i, fs, budget): label
            for label, fs in flown
            for i in range(runs)
        }
        for future in as_completed(futures):
            results.append({"controller": futures[future], **future.result()})
            progress.advance(task)
    order = [label for label, _ in flown]
    results.sort(key=lambda r: (order.index(r["controller"]), r["seed"]))
    by_controller = {label: [r for r in results if r["controller"] == label] for label in order}
    title = "Monte Carlo campaign: paper disturbances, one +-spread draw per seed"
    aggregates = {label: aggregate(rs) for label, rs in by_controller.items()}
    result = {
        "aggregate": aggregates[order[0]],
        "controllers": aggregates,
        "wall_time_s": round(time.monotonic() - start, 2),
        "plot": str(histograms(by_controller, s.out / "campaign.png", title)),
        "controller_plot": str(
            controller_figures(aggregates, s.out / "controllers.png", f"{title}: controller figures")
        ),
        "out": str(s.out),
        "runs": results,
    }
    (s.out / "campaign.json").write_text(json.dumps(result, indent=1))
    if s.json:
        print(json.dumps(result))
    else:
        console.print_json(json.dumps(result["controllers"]))
        console.print(f"campaign written to {s.out}")
    return 0 if all(a["completed"] == runs for a in aggregates.values()) else 1
