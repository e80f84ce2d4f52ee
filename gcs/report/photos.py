"""One row per camera shot (pure): where each photo was taken and the ground it shows.

The shots are the flight's CAMERA_FEEDBACK messages (or CAMERA_TRIGGER with the pose interpolated,
see :mod:`gcs.report.telemetry`). The camera is fixed to the airframe looking down the body z axis with
the image top toward the nose, so the camera's attitude is the aircraft's at the shot. Footprints
come from the sensor's field of view (:class:`~gcs.report.coverage.FieldOfView`), projected through
that attitude onto flat ground at home altitude (:func:`gcs.report.coverage.footprint`).

Image names are those a camera gives its files, ``IMG_0001.JPG`` for image index 0. Heights: AMSL
from the message (home altitude + height above home when the message has none) and above ground =
AMSL - home altitude. Angles in degrees: roll right wing down, pitch nose up, yaw 0..360 clockwise
from true north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

from gcs.report.coverage import FieldOfView, footprint
from gcs.report.geometry import to_en
from gcs.report.telemetry import Flight


@dataclass(frozen=True)
class Photo:
    """One shot. ``time_s``: the vehicle's time stamp of the shot (s; from CAMERA_FEEDBACK's
    time_usec, else the log time of the trigger). ``east_m``/``north_m``: the centre in the frame at
    home (:func:`origin_of`). ``footprint_en``: ground corners (east, north m), ``footprint_latlon``:
    the same as (lat, lon) deg, both in the order front-right, front-left, back-left, back-right of
    the image; None without a field of view or when a corner ray misses the ground."""

    image: str
    index: int
    time_s: float
    time_usec: int | None
    lat: float
    lon: float
    alt_amsl_m: float
    height_m: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    east_m: float
    north_m: float
    footprint_en: np.ndarray | None
    footprint_latlon: list[tuple[float, float]] | None


def image_name(index: int) -> str:
    """The file name of image ``index`` (0-based) as the camera numbers its files from 1."""
    return f"IMG_{index + 1:04d}.JPG"


def origin_of(flight: Flight) -> tuple[float, float, float]:
    """Home (lat, lon deg, alt m AMSL): the ground plane and local frame of the footprints; without a
    HOME_POSITION, the first shot's place with its AMSL minus its height above home."""
    if flight.home is not None:
        return flight.home
    first = flight.triggers[0] if flight.triggers else None
    if first is None:
        return (0.0, 0.0, 0.0)
    ground = first.alt_amsl - first.alt if first.alt_amsl is not None else 0.0
    return (first.lat, first.lon, ground)


def photos(flight: Flight, fov: FieldOfView | None) -> list[Photo]:
    """Every shot of ``flight`` in log order, with its footprint when ``fov`` is given."""
    origin = origin_of(flight)
    out: list[Photo] = []
    for n, shot in enumerate(flight.triggers):
        index = shot.index if shot.index is not None else n
        amsl = shot.alt_amsl if shot.alt_amsl is not None else origin[2] + shot.alt
        height = amsl - origin[2]
        e, nn = (float(v) for v in to_en(shot.lat, shot.lon, origin))
        quad = footprint(e, nn, height, shot.roll, shot.pitch, shot.yaw, fov) if fov is not None else None
        corners = None
        if quad is not None:
            lat, lon, _ = pymap3d.enu2geodetic(quad[:, 0], quad[:, 1], 0.0, *origin)
            corners = [(float(a), float(b)) for a, b in zip(lat, lon, strict=True)]
        out.append(
            Photo(
                image_name(index),
                index,
                shot.time_usec * 1e-6 if shot.time_usec is not None else shot.t,
                shot.time_usec,
                shot.lat,
                shot.lon,
                amsl,
                height,
                math.degrees(shot.roll),
                math.degrees(shot.pitch),
                math.degrees(shot.yaw) % 360.0,
                e,
                nn,
                quad,
                corners,
            )
        )
    return out


def nominal_footprint_m(fov: FieldOfView, height_m: float) -> tuple[float, float]:
    """(across, along) track size (m) of a level shot's footprint ``height_m`` above the ground."""
    return 2 * fov.tan_half_across * height_m, 2 * fov.tan_half_along * height_m
