"""`cropwing photos FLIGHT.tlog`: the photo table of a flight as photogrammetry and GIS tools read it.

Writes photos.csv, OpenDroneMap's geo.txt, photos.geojson and photos.kml (see
:mod:`gcs.report.photo_files`) from the CAMERA_FEEDBACK (or CAMERA_TRIGGER) messages of any MAVLink
tlog. Footprints need the sensor: ``--survey FILE`` or the survey.json `cropwing fly` writes beside
its tlogs; without one the files hold the photo centres only.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gcs.replay import load_survey, read_messages
from gcs.report import extract, survey_file
from gcs.report.photo_files import write_photo_files
from gcs.report.photos import photos

PROG = "cropwing photos"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("tlog", help="the .tlog with the flight's camera messages")
    p.add_argument("--survey", metavar="FILE", help="survey.json with the sensor (default: beside the tlog)")
    p.add_argument("--out", metavar="DIR", help="folder for the files (default: TLOG's folder/STEM-photos)")
    p.add_argument("--json", action="store_true", help="print {photos, files} as one JSON object on stdout")
    return p


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    tlog = Path(args.tlog)
    if not tlog.is_file():
        print(f"{PROG}: no such tlog {args.tlog!r}", file=sys.stderr)
        return 2
    if args.survey is not None and not Path(args.survey).is_file():
        print(f"{PROG}: --survey file {args.survey!r} does not exist", file=sys.stderr)
        return 2
    try:
        survey = load_survey(tlog, Path(args.survey) if args.survey else None)[0]
        fov = survey.fov if survey is not None else None
        flight = extract(read_messages(tlog))
    except survey_file.BadSurveyFile as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"{PROG}: cannot read tlog {args.tlog!r}: {exc}", file=sys.stderr)
        return 2
    shots = photos(flight, fov)
    if not shots:
        print(f"{PROG}: {args.tlog!r} holds no CAMERA_FEEDBACK or CAMERA_TRIGGER message", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else tlog.parent / f"{tlog.stem}-photos"
    try:
        files = write_photo_files(shots, out, f"photos of {tlog.name}")
    except OSError as exc:
        print(f"{PROG}: cannot write --out {str(out)!r}: {exc.strerror}", file=sys.stderr)
        return 2
    result = {
        "photos": len(shots),
        "footprints": fov is not None,
        "files": {k: str(v) for k, v in files.items()},
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{len(shots)} photos written to {out}", file=sys.stderr)
    return 0
