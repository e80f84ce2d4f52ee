"""Writes a report folder: summary.json, the PNG figures, the photo files and the quality report.

Photo files (:mod:`gcs.report.photo_files`): photos.csv, geo.txt, photos.geojson, photos.kml.
Quality report (:mod:`gcs.report.quality`, :mod:`gcs.report.quality_page`): quality.json, gaps.geojson,
quality.png and report.html.
"""

from __future__ import annotations

import json
from pathlib import Path

from gcs.report import plots, survey_file, tube_plot
from gcs.report.metrics import Analysis, Survey
from gcs.report.photo_files import write_photo_files
from gcs.report.photos import origin_of, photos
from gcs.report.quality import assess, gaps_geojson
from gcs.report.quality_page import quality_map, write_html
from gcs.report.telemetry import Flight


def write_report(
    out_dir: Path,
    flight: Flight,
    an: Analysis,
    title: str,
    swath_width_m: float | None = None,
    survey: Survey | None = None,
) -> dict[str, str]:
    """Write the figures, ``summary.json``, the photo files and the quality report into ``out_dir``;
    returns {name: path}. ``survey`` (field and sensor) defaults to the ``survey.json`` in
    ``out_dir``, where `cropwing fly` writes it; without either, photos have no footprints and the
    quality report no coverage."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if survey is None and (out_dir / survey_file.NAME).is_file():
        survey = survey_file.read(out_dir / survey_file.NAME)[0]
    files = {
        "trajectory": plots.trajectory(
            an, out_dir / "trajectory.png", f"{title}: trajectory over the field", swath_width_m
        ),
        "errors": plots.errors(an, out_dir / "errors.png", f"{title}: tracking errors"),
        "commands": plots.commands(
            flight, out_dir / "commands.png", f"{title}: surface and throttle commands"
        ),
        "coverage": plots.coverage_map(an, out_dir / "coverage.png", f"{title}: coverage"),
        # the TRMPC's x - z per state against its tube bounds (none for PID, LQR)
        "tube": tube_plot.tube_errors(flight, out_dir / "tube.png", f"{title}: x - z against the tube"),
    }
    summary_path = out_dir / "summary.json"
    summary_path.write_text(json.dumps(an.summary, indent=1))
    files["summary"] = summary_path
    files.update(write_quality_report(out_dir, flight, an.summary, title, survey, files))
    return {name: str(path) for name, path in files.items() if path is not None}


def write_quality_report(
    out_dir: Path, flight: Flight, flight_summary: dict, title: str, survey: Survey | None, figures: dict
) -> dict[str, Path]:
    """The photo files and the quality report of ``flight`` (``figures``: the report's PNGs by name,
    embedded in the page when present)."""
    survey = survey or Survey()
    shots = photos(flight, survey.fov)
    files: dict[str, Path] = dict(write_photo_files(shots, out_dir, title))
    origin = origin_of(flight)
    q = assess(shots, origin, survey.field_latlon, survey.fov, survey.camera)
    files["quality"] = out_dir / "quality.json"
    files["quality"].write_text(json.dumps(q.summary, indent=1))
    files["gaps"] = out_dir / "gaps.geojson"
    files["gaps"].write_text(json.dumps(gaps_geojson(q, origin)))
    files["quality_map"] = quality_map(q, shots, out_dir / "quality.png", f"{title}: imagery")
    embedded = {"photo footprints and gaps": files["quality_map"]}
    for name, caption in (
        ("coverage", "images per field cell"),
        ("trajectory", "flown path"),
        ("errors", "tracking errors"),
        ("tube", "x - z against the tube bounds"),
    ):
        if figures.get(name) is not None:
            embedded[caption] = figures[name]
    files["html"] = write_html(out_dir / "report.html", title, q, flight_summary, embedded)
    return files
