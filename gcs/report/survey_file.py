"""``survey.json``: what the report needs to know about a plan beyond its MAVLink items.

`cropwing fly` writes it into the report folder beside the tlog, so `cropwing replay` of that tlog
finds the field outline, the sensor's field of view and the overlaps again. Format (JSON)::

    {"field": [[lat, lon], ...], "tan_half_along": t, "tan_half_across": t,
     "frontal_overlap": f, "side_overlap": s, "cruise_speed_mps": v, "swath_width_m": w,
     "camera": {"sensor_width_mm": w, "sensor_height_mm": h, "image_width_px": W,
                "image_height_px": H, "focal_length_mm": f, "landscape": true} or null}

Angles as tangents, overlaps as fractions, speeds m/s, widths m; ``camera`` (optional, absent in
older files) only for an imaging sensor.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from gcs.planning.camera import Camera
from gcs.report.coverage import FieldOfView
from gcs.report.metrics import Survey

NAME = "survey.json"


class BadSurveyFile(ValueError):
    """A survey.json that cannot be used; the message names the file and the key."""


def write(path: Path, survey: Survey, swath_width_m: float | None) -> Path:
    data = {
        "field": [list(p) for p in (survey.field_latlon or [])],
        "tan_half_along": survey.fov.tan_half_along if survey.fov else None,
        "tan_half_across": survey.fov.tan_half_across if survey.fov else None,
        "frontal_overlap": survey.frontal_overlap,
        "side_overlap": survey.side_overlap,
        "cruise_speed_mps": survey.cruise_speed_mps,
        "swath_width_m": swath_width_m,
        "camera": asdict(survey.camera) if survey.camera else None,
    }
    path.write_text(json.dumps(data, indent=1))
    return path


def read(path: Path) -> tuple[Survey, float | None]:
    """The Survey and swath width stored in ``path``."""
    try:
        data = json.loads(Path(path).read_text())
        fov = None
        if data.get("tan_half_along") and data.get("tan_half_across"):
            fov = FieldOfView(float(data["tan_half_along"]), float(data["tan_half_across"]))
        field = [(float(lat), float(lon)) for lat, lon in data.get("field") or []] or None
        camera = Camera(**data["camera"]) if data.get("camera") else None
        survey = Survey(
            field,
            fov,
            float(data.get("frontal_overlap", 0.0)),
            float(data.get("side_overlap", 0.0)),
            data.get("cruise_speed_mps"),
            camera,
        )
        return survey, data.get("swath_width_m")
    except (OSError, ValueError, TypeError, KeyError) as exc:
        raise BadSurveyFile(f"cannot use survey file {path}: {exc}") from exc
