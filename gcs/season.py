"""`cropwing season SEASON.toml`: a season of flights over several fields and dates, one table to compare
them.

Each (flight, seed) of the season file (:mod:`gcs.season_plan`: fields, dates, wind forecast,
turbulence, seeds) is planned and flown in-process (:mod:`gcs.runner.in_process`, the SIL flight that
`cropwing campaign` flies), one after the other; progress goes to stderr. The results are one row per
flight in ``season.csv`` (columns: :data:`COLUMNS`; CSV only, no Parquet: pyarrow is not a cropwing
dependency) and ``season.json``; ``--reports`` also writes each flight's full report folder (figures,
photo files, quality page) under the output folder.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import re
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from gcs import mission_source
from gcs.inputs import BadInput
from gcs.planning.camera import Camera
from gcs.planning.errors import PlanningError
from gcs.planning.scenario import default_scenario, load_scenario
from gcs.report import analyse, extract, write_report
from gcs.report.photos import origin_of, photos
from gcs.report.quality import assess
from gcs.runner.hil import budget_s
from gcs.runner.in_process import fly_in_process
from gcs.runner.settings import Settings, parser, settings_from, with_home
from gcs.season_plan import SeasonFlight, read_season

PROG = "cropwing season"
#: the table's columns: the flight's conditions, then its figures
COLUMNS = (
    "flight",
    "date",
    "wind_from_deg",
    "wind_speed_mps",
    "turbulence",
    "seed",
    "mission_complete",
    "flight_time_s",
    "distance_m",
    "lanes",
    "lanes_flown",
    "cte_lane_rms_m",
    "cte_lane_max_m",
    "err_h_rms_m",
    "err_v_rms_mps",
    "triggers",
    "coverage_pct",
    "footprint_coverage_pct",
    "gaps",
    "gap_area_m2",
    "field_area_m2",
    "gsd_median_cm",
    "front_overlap_median_pct",
    "side_overlap_median_pct",
    "wall_time_s",
)


def arg_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0].replace("\n", " "))
    p.add_argument("season", metavar="SEASON.toml", help="the season's flights (see gcs/season_plan.py)")
    p.add_argument("--out", metavar="DIR", help="output folder (default flights/season-YYYYmmdd-HHMMSS)")
    p.add_argument("--reports", action="store_true", help="also write each flight's report folder")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    return p


def _median(spread: dict | None):
    return None if spread is None else spread["median"]


def flight_row(sf: SeasonFlight, summary: dict, quality: dict, wall_s: float) -> dict:
    """One table row (:data:`COLUMNS`) from a flight's analysis summary and quality summary."""
    row = {
        "flight": sf.name,
        "date": sf.date,
        "wind_from_deg": sf.wind_from_deg,
        "wind_speed_mps": sf.wind_speed_mps,
        "turbulence": sf.turbulence,
        "seed": sf.seed,
        **{k: summary.get(k) for k in COLUMNS[6:17]},
        "footprint_coverage_pct": quality.get("coverage_pct"),
        "gaps": quality.get("gaps"),
        "gap_area_m2": quality.get("gap_area_m2"),
        "field_area_m2": quality.get("field_area_m2"),
        "gsd_median_cm": _median(quality.get("gsd_cm")),
        "front_overlap_median_pct": _median(quality.get("front_overlap_pct")),
        "side_overlap_median_pct": _median(quality.get("side_overlap_pct")),
        "wall_time_s": round(wall_s, 2),
    }
    return row


def write_table(rows: list[dict], path: Path) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows({k: "" if v is None else v for k, v in row.items()} for row in rows)
    return path


def _survey_with_camera(source, s: Settings):
    """The mission's survey with the scenario's camera, when its sensor is an imaging one (GSD)."""
    scenario = load_scenario(s.scenario) if s.scenario else default_scenario()
    camera = scenario.sensor if isinstance(scenario.sensor, Camera) else None
    return dataclasses.replace(source.survey, camera=camera)


def _prepare(flights: list[SeasonFlight], out: Path) -> list[tuple]:
    """(flight, settings, mission source, survey) per flight, all checked before the first flies."""
    now = time.localtime()
    sources: dict[tuple, tuple] = {}
    prepared = []
    for sf in flights:
        args = parser(PROG, "").parse_args([*sf.argv, f"--out={out}"])
        s = settings_from(args, now, "season")
        # each forecast gets its own plan: the field is planned for the wind the flight is flown in
        key = (s.target, s.scenario, s.plan_forecast(), s.plan_turbulence())
        if key not in sources:
            source = mission_source.load(s.target, s.scenario, None, s.plan_forecast(), s.plan_turbulence())
            sources[key] = (source, _survey_with_camera(source, s))
        # like every flight command: the flight starts at the home of the mission flown
        prepared.append((sf, with_home(s, sources[key][0].home), *sources[key]))
    return prepared


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "flight"


def main(argv: list[str]) -> int:
    args = arg_parser().parse_args(argv)
    console = Console(stderr=True)
    out = Path(args.out) if args.out else Path("flights") / time.strftime("season-%Y%m%d-%H%M%S")
    try:
        prepared = _prepare(read_season(Path(args.season)), out)
        out.mkdir(parents=True, exist_ok=True)
    except (BadInput, PlanningError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{PROG}: cannot write --out {str(out)!r}: {exc.strerror}", file=sys.stderr)
        return 2
    rows: list[dict] = []
    start = time.monotonic()
    columns = [TextColumn("[bold]season {task.description}"), BarColumn(), MofNCompleteColumn()]
    with Progress(*columns, TimeElapsedColumn(), console=console) as progress:
        task = progress.add_task("", total=len(prepared))
        for n, (sf, s, source, survey) in enumerate(prepared, 1):
            progress.update(task, description=f"{sf.name} {sf.date or ''} seed {sf.seed}")
            t0 = time.monotonic()
            sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
            flight = extract(sil.messages)
            an = analyse(flight, survey)
            shots = photos(flight, survey.fov)
            quality = assess(shots, origin_of(flight), survey.field_latlon, survey.fov, survey.camera)
            rows.append(flight_row(sf, an.summary, quality.summary, time.monotonic() - t0))
            if args.reports:
                folder = out / f"{n:02d}-{_slug(sf.name)}-{sf.date or 'nodate'}-seed{sf.seed}"
                title = f"{sf.name} {sf.date or ''} seed {sf.seed}"
                write_report(folder, flight, an, title, source.swath_width_m, survey)
            progress.advance(task)
    table = write_table(rows, out / "season.csv")
    result = {
        "flights": len(rows),
        "completed": sum(1 for r in rows if r["mission_complete"]),
        "wall_time_s": round(time.monotonic() - start, 2),
        "table": str(table),
        "out": str(out),
        "rows": rows,
    }
    (out / "season.json").write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        console.print(f"season of {len(rows)} flights written to {table}")
    return 0 if result["completed"] == len(rows) else 1
