"""`cropwing replay FLIGHT.tlog`: the flight's metrics and figures from a tlog alone.

Only standard MAVLink messages are used (see :mod:`gcs.report.telemetry`), so tlogs of other MAVLink
vehicles work too. The mission comes from the upload/download traffic in the tlog, or from
``--mission PLAN`` (.plan or .waypoints). The field outline and sensor, needed for coverage, come from
``--survey FILE`` or the ``survey.json`` that `cropwing fly` writes beside its tlog; without them
coverage is reported as unknown.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gcs.report import analyse, extract, survey_file, write_report
from gcs.report.table import print_summary
from gcs.tlog import read_tlog


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cropwing replay", description=__doc__.split("\n\n")[0])
    p.add_argument("tlog", help="the .tlog to analyse")
    p.add_argument(
        "--mission", metavar="PLAN", help="the mission flown (.plan or .waypoints), if not the one in the log"
    )
    p.add_argument(
        "--survey", metavar="FILE", help="survey.json with field and sensor (default: beside the tlog)"
    )
    p.add_argument(
        "--vref", type=float, metavar="M/S", help="airspeed reference when neither mission nor survey has one"
    )
    p.add_argument("--out", metavar="DIR", help="report folder (default: TLOG's folder/STEM-replay)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    return p


def load_mission_file(path: Path) -> list:
    """Mission items of a .plan or .waypoints file (the planner's readers)."""
    from gcs.planning.formats import read_mission

    return read_mission(path).items


def read_messages(tlog: Path) -> list:
    """Every message of ``tlog``; ValueError naming the file when pymavlink cannot parse it (it raises
    assorted errors on bytes that are no tlog) and OSError when it cannot be read."""
    try:
        return list(read_tlog(tlog))
    except OSError:
        raise
    except Exception as exc:  # noqa: BLE001 (pymavlink's parser fails in many ways on junk)
        raise ValueError(f"{tlog} is not a readable tlog ({type(exc).__name__}: {exc})") from None


def load_survey(tlog: Path, survey_path: Path | None):
    """(Survey, swath width) from ``survey_path`` or the survey.json beside ``tlog``; (None, None)
    when neither exists. Raises BadSurveyFile for a file that cannot be used."""
    candidate = survey_path or (tlog.parent / survey_file.NAME)
    if survey_path is not None or candidate.is_file():
        return survey_file.read(candidate)
    return None, None


def replay(
    tlog: Path, mission: Path | None = None, survey_path: Path | None = None, vref: float | None = None
):
    """(flight, analysis, swath width) of a tlog; raises FileNotFoundError / ValueError on bad input."""
    flight = extract(read_messages(tlog))
    if mission is not None:
        flight.mission = load_mission_file(mission)
    survey, swath = load_survey(tlog, survey_path)
    return flight, analyse(flight, survey, v_ref=vref), swath


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    tlog = Path(args.tlog)
    if not tlog.is_file():
        print(f"cropwing replay: no such tlog {args.tlog!r}", file=sys.stderr)
        return 2
    for name, value in (("--mission", args.mission), ("--survey", args.survey)):
        if value is not None and not Path(value).is_file():
            print(f"cropwing replay: {name} file {value!r} does not exist", file=sys.stderr)
            return 2
    if args.vref is not None and not args.vref > 0:
        print(f"cropwing replay: --vref {args.vref!r} must be a positive airspeed in m/s", file=sys.stderr)
        return 2
    try:
        survey_path = Path(args.survey) if args.survey else None
        flight, an, swath = replay(tlog, Path(args.mission) if args.mission else None, survey_path, args.vref)
        survey = load_survey(tlog, survey_path)[0]
    except (OSError, ValueError, survey_file.BadSurveyFile) as exc:
        print(f"cropwing replay: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else tlog.parent / f"{tlog.stem}-replay"
    files = write_report(out, flight, an, f"replay of {tlog.name}", swath, survey)
    if args.json:
        print(json.dumps({**an.summary, "report": files}))
    else:
        print_summary(an.summary, f"replay of {tlog}")
        print(f"report written to {out}", file=sys.stderr)
    return 0
