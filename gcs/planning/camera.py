"""Camera / crop-sensor footprint maths: GSD <-> altitude, footprint, lane spacing, trigger distance.

Footprints are on flat ground below the aircraft, in metres. ``side`` is across the flight line (it
sets the lane spacing), ``front`` along it (it sets the trigger distance). GSD is in cm/px at the
edges (files, CLI) and m/px nowhere: this module takes and returns cm/px as QGC does.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs.planning.errors import PlanningError


@dataclass(frozen=True)
class Camera:
    """A frame camera. Sensor sizes in mm, image sizes in px, focal length in mm.

    landscape: the image's long (width) axis lies across the flight line.
    """

    sensor_width_mm: float
    sensor_height_mm: float
    image_width_px: int
    image_height_px: int
    focal_length_mm: float
    landscape: bool = True

    def gsd_cm(self, altitude_m: float) -> tuple[float, float]:
        """GSD (cm/px) along the image width and height axes at ``altitude_m`` above ground."""
        gw = altitude_m * self.sensor_width_mm * 100.0 / (self.image_width_px * self.focal_length_mm)
        gh = altitude_m * self.sensor_height_mm * 100.0 / (self.image_height_px * self.focal_length_mm)
        return gw, gh

    def altitude_for_gsd(self, gsd_cm: float) -> float:
        """Highest altitude (m) at which both image axes reach ``gsd_cm`` (QGC uses the width axis only)."""
        per_m_w = self.sensor_width_mm * 100.0 / (self.image_width_px * self.focal_length_mm)
        per_m_h = self.sensor_height_mm * 100.0 / (self.image_height_px * self.focal_length_mm)
        return gsd_cm / max(per_m_w, per_m_h)

    def footprint_m(self, altitude_m: float) -> tuple[float, float]:
        """(side, front) ground footprint (m) at ``altitude_m``."""
        width = altitude_m * self.sensor_width_mm / self.focal_length_mm
        height = altitude_m * self.sensor_height_mm / self.focal_length_mm
        return (width, height) if self.landscape else (height, width)


@dataclass(frozen=True)
class FootprintSensor:
    """A non-imaging crop sensor (like the paper's): footprint (m) measured at a reference altitude (m).

    The footprint scales linearly with altitude (a fixed field of view).
    """

    side_m: float
    front_m: float
    reference_altitude_m: float

    def footprint_m(self, altitude_m: float) -> tuple[float, float]:
        scale = altitude_m / self.reference_altitude_m
        return self.side_m * scale, self.front_m * scale


@dataclass(frozen=True)
class Coverage:
    """What a sensor gives at one altitude with the requested overlaps (all metres, cm/px, seconds)."""

    altitude_m: float
    footprint_side_m: float
    footprint_front_m: float
    lane_spacing_m: float
    trigger_distance_m: float
    gsd_cm: tuple[float, float] | None


def coverage(
    sensor: Camera | FootprintSensor, altitude_m: float, side_overlap: float, front_overlap: float
) -> Coverage:
    """Lane spacing and trigger distance from overlaps given as fractions in [0, 1)."""
    for name, value in (("side overlap", side_overlap), ("front overlap", front_overlap)):
        if not 0.0 <= value < 1.0:
            raise PlanningError(f"{name} {value * 100:g} % is outside [0, 100) %")
    side, front = sensor.footprint_m(altitude_m)
    gsd = sensor.gsd_cm(altitude_m) if isinstance(sensor, Camera) else None
    return Coverage(altitude_m, side, front, side * (1.0 - side_overlap), front * (1.0 - front_overlap), gsd)


def trigger_check(cov: Coverage, max_ground_speed_mps: float, min_interval_s: float) -> dict:
    """Whether the camera can fire every trigger distance at the fastest ground speed (tailwind).

    Returns interval (s) between shots, whether it is >= the camera's minimum, and the largest
    front overlap (%) that would keep the camera within its minimum interval.
    """
    interval = cov.trigger_distance_m / max_ground_speed_mps
    needed = min_interval_s * max_ground_speed_mps
    max_overlap = max(0.0, 1.0 - needed / cov.footprint_front_m) * 100.0
    return {
        "interval_s": interval,
        "min_interval_s": min_interval_s,
        "ok": interval >= min_interval_s,
        "max_front_overlap_pct": max_overlap,
    }
