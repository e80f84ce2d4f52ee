"""Sensor models: IMU, magnetometer, barometer, differential pressure, GPS (10 Hz), from ground truth.

White Gaussian noise from the plant's seeded sensor stream. A sample draws a fixed number of normals
(and a fixed number more when a GPS fix is due), so the stream is reproducible from the seed alone.
Units: accelerometer m/s^2 (specific force, body FRD: about -9.81 on z in level flight), gyro rad/s,
magnetometer gauss (body), pressures hPa, temperature deg C, GPS degrees / metres AMSL / m/s NED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.observe import (
    S_AX,
    S_AY,
    S_AZ,
    S_DIFF,
    S_GX,
    S_GY,
    S_GZ,
    S_MX,
    S_MY,
    S_MZ,
    S_PALT,
    S_PRESS,
    S_SIZE,
    S_TEMP,
    sensor_values,
)

ACCEL_SIGMA = 0.05  # m/s^2
GYRO_SIGMA = 0.003  # rad/s
MAG_SIGMA = 0.002  # gauss
BARO_SIGMA_HPA = 0.015  # about 0.12 m
DIFF_SIGMA_HPA = 0.003  # 0.3 Pa: ~0.02 m/s at cruise
GPS_HORIZONTAL_SIGMA = 0.4  # m
GPS_VERTICAL_SIGMA = 0.8  # m
GPS_VELOCITY_SIGMA = 0.05  # m/s
# A fixed Earth field (NED, gauss) close to WMM for northern Italy: 0.47 G, inclination 61.5 deg,
# declination 3.3 deg E. The plant flies small fields, so one field for every home is enough.
EARTH_FIELD_NED = (0.2229, 0.0129, 0.4113)


@dataclass(frozen=True)
class GpsFix:
    """One GPS fix: position (deg, m AMSL), NED velocity (m/s), course over ground (rad), accuracy (m)."""

    time_usec: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    velocity_ned_mps: tuple[float, float, float]
    ground_speed_mps: float
    course_rad: float
    eph_m: float
    epv_m: float
    satellites: int


@dataclass(frozen=True)
class Sensors:
    """One sensor sample (what HIL_SENSOR carries); ``gps`` is a fresh fix or None when none was due."""

    time_usec: int
    accel_mps2: tuple[float, float, float]
    gyro_radps: tuple[float, float, float]
    mag_gauss: tuple[float, float, float]
    abs_pressure_hpa: float
    diff_pressure_hpa: float
    pressure_alt_m: float
    temperature_c: float
    gps: GpsFix | None


class SensorModel:
    """Draws sensor samples from the plant state with noise from ``rng`` (a numpy Generator)."""

    def __init__(self, rng: np.random.Generator):
        self._rng = rng
        self._sigma = np.array(
            [ACCEL_SIGMA] * 3 + [GYRO_SIGMA] * 3 + [MAG_SIGMA] * 3 + [BARO_SIGMA_HPA, DIFF_SIGMA_HPA]
        )
        self._field = np.array(EARTH_FIELD_NED)
        self._out = np.zeros(S_SIZE)

    def sample(self, x: np.ndarray, aux: np.ndarray, truth, alt_amsl_m: float, gps_due: bool) -> Sensors:
        """``x``, ``aux``: the physics state and forces() read-out behind ``truth`` (a Truth)."""
        sensor_values(x, aux, alt_amsl_m, self._field, self._sigma, self._rng.standard_normal(11), self._out)
        v = self._out.tolist()
        return Sensors(
            time_usec=truth.time_usec,
            accel_mps2=(v[S_AX], v[S_AY], v[S_AZ]),
            gyro_radps=(v[S_GX], v[S_GY], v[S_GZ]),
            mag_gauss=(v[S_MX], v[S_MY], v[S_MZ]),
            abs_pressure_hpa=v[S_PRESS],
            diff_pressure_hpa=v[S_DIFF],
            pressure_alt_m=v[S_PALT],
            temperature_c=v[S_TEMP],
            gps=self._gps(truth) if gps_due else None,
        )

    def _gps(self, truth) -> GpsFix:
        n = self._rng.standard_normal(6).tolist()
        lat0 = math.radians(truth.lat_deg)
        dlat = GPS_HORIZONTAL_SIGMA * n[0] / 6371000.0
        dlon = GPS_HORIZONTAL_SIGMA * n[1] / (6371000.0 * math.cos(lat0))
        vn, ve, vd = (v + GPS_VELOCITY_SIGMA * k for v, k in zip(truth.velocity_ned_mps, n[3:6], strict=True))
        return GpsFix(
            time_usec=truth.time_usec,
            lat_deg=truth.lat_deg + math.degrees(dlat),
            lon_deg=truth.lon_deg + math.degrees(dlon),
            alt_amsl_m=truth.alt_amsl_m + GPS_VERTICAL_SIGMA * n[2],
            velocity_ned_mps=(vn, ve, vd),
            ground_speed_mps=math.hypot(vn, ve),
            course_rad=math.atan2(ve, vn),
            eph_m=GPS_HORIZONTAL_SIGMA * 2.5,
            epv_m=GPS_VERTICAL_SIGMA * 2.5,
            satellites=12,
        )
