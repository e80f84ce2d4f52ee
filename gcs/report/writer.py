"""Writes a report folder: summary.json and the PNG figures."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.report import plots
from gcs.report.metrics import Analysis
from gcs.report.telemetry import Flight


def write_report(
    out_dir: Path, flight: Flight, an: Analysis, title: str, swath_width_m: float | None = None
) -> dict[str, str]:
    """Write the figures and ``summary.json`` into ``out_dir``; returns {name: path}."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {
        "trajectory": plots.trajectory(
            an, out_dir / "trajectory.png", f"{title}: trajectory over the field", swath_width_m
        ),
        "errors": plots.errors(an, out_dir / "errors.png", f"{title}: tracking errors"),
        "commands": plots.commands(
            flight, out_dir / "commands.png", f"{title}: surface and throttle commands"
        ),
        "coverage": plots.coverage_map(an, out_dir / "coverage.png", f"{title}: coverage"),
    }
    summary_path = out_dir / "summary.json"
    summary_path.write_text(json.dumps(an.summary, indent=1))
    files["summary"] = summary_path
    return {name: str(path) for name, path in files.items() if path is not None}
