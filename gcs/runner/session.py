"""The steps around a flight that every flight command takes: the mission to fly, the files written
beside it, and the summary of what was flown."""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from gcs import mission_source
from gcs.inputs import BadInput
from gcs.mission_source import MissionSource
from gcs.planning.errors import PlanningError
from gcs.processes import terminate_on_sigterm
from gcs.report import Analysis, Flight, analyse, extract, survey_file, write_report
from gcs.runner.settings import Settings, with_home


def start(prog: str, checked_settings: Callable[[], Settings]) -> tuple[Settings, MissionSource] | None:
    """The settings (``checked_settings()``, which raises BadInput on bad input) and the mission to
    fly with them (a field planned now, or a plan file; the flight starts at its home unless --home
    says otherwise); None after printing a one-line error naming
    the bad input (the caller exits 2). From here on SIGTERM and SIGHUP end the command through its
    cleanup, so no child outlives it."""
    try:
        s = checked_settings()
        source = mission_source.load(
            s.target, s.scenario, s.field_name, s.plan_forecast(), s.plan_turbulence()
        )
    except (BadInput, PlanningError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return None
    terminate_on_sigterm()
    return with_home(s, source.home), source


def write_mission_files(source: MissionSource, out: Path) -> None:
    """The plan files (when the mission was planned now) and ``survey.json`` (field and sensor, for
    `cropwing replay`) into ``out``; OSError if the folder cannot be written."""
    out.mkdir(parents=True, exist_ok=True)
    mission_source.write_plan_files(source, out)
    survey_file.write(out / survey_file.NAME, source.survey, source.swath_width_m)


@dataclass
class Summary:
    """A flight's telemetry as arrays, its analysis, and the report files written ({name: path})."""

    flight: Flight
    analysis: Analysis
    files: dict[str, str]


def summarise(messages: list, source: MissionSource, folder: Path | None, title: str) -> Summary | None:
    """Analyse a flight's received messages against the mission's survey; with ``folder``, write its
    report (figures and summary.json) there. None when the messages hold no position (nothing flew)."""
    flight = extract(messages)
    if not len(flight.position["t"]):
        return None
    an = analyse(flight, source.survey)
    files = write_report(folder, flight, an, title, source.swath_width_m) if folder is not None else {}
    return Summary(flight, an, files)
