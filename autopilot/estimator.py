"""State estimation: the plant's ground truth (HIL_STATE_QUATERNION), optionally with sensor noise.

:class:`Estimator` is the interface; :class:`TruthEstimator` is the first implementation, and a
sensor-fusion estimator (reading HIL_SENSOR and HIL_GPS) can replace it behind the same ``update``.

The truth message carries no angle of attack or sideslip, so they come from the air-relative
velocity: ground velocity minus a wind estimate, rotated into the body frame. The horizontal wind
estimate is a first-order low-pass of (ground velocity - true airspeed along the heading); the
vertical wind is taken as zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.geo import LocalFrame


@dataclass(frozen=True, slots=True)
class TruthSample:
    """The fields of one HIL_STATE_QUATERNION in SI units.

    q: attitude quaternion (w, x, y, z), body FRD w.r.t. NED; rates rad/s; lat/lon deg; alt m AMSL;
    vel_ned: m/s; true_airspeed: m/s; time_s: HIL time.
    """

    time_s: float
    q: tuple[float, float, float, float]
    p: float
    q_rate: float
    r: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    vel_ned: tuple[float, float, float]
    true_airspeed: float


@dataclass(frozen=True, slots=True)
class Estimate:
    state: VehicleState
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    wind_ned: tuple[float, float, float]


class Estimator(Protocol):
    def update(self, sample: TruthSample, frame: LocalFrame) -> Estimate: ...

    def retune(self, params) -> None:
        """Take the EST_* parameters of the store ``params`` (after one changed)."""
        ...


def quat_to_euler(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """Roll, pitch, yaw (3-2-1, rad) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def ned_to_body(
    roll: float, pitch: float, yaw: float, v: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Rotate an NED vector into body FRD by the 3-2-1 Euler angles (rad)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    n, e, d = v
    u = cp * cy * n + cp * sy * e - sp * d
    vb = (sr * sp * cy - cr * sy) * n + (sr * sp * sy + cr * cy) * e + sr * cp * d
    wb = (cr * sp * cy + sr * sy) * n + (cr * sp * sy - sr * cy) * e + cr * cp * d
    return u, vb, wb


class TruthEstimator:
    """Ground truth plus zero-mean Gaussian noise (standard deviations in SI units; 0 = none),
    drawn from a numpy Generator seeded with ``seed``."""

    def __init__(
        self,
        seed: int = 0,
        pos_sigma_m: float = 0.0,
        vel_sigma_mps: float = 0.0,
        att_sigma_rad: float = 0.0,
        wind_tau_s: float = 5.0,
    ) -> None:
        self._rng = np.random.default_rng(seed)
        self.pos_sigma_m = pos_sigma_m
        self.vel_sigma_mps = vel_sigma_mps
        self.att_sigma_rad = att_sigma_rad
        self.wind_tau_s = wind_tau_s
        self._wind = [0.0, 0.0]
        self._last_time: float | None = None

    @classmethod
    def from_params(cls, seed: int, params) -> TruthEstimator:
        """Seeded with ``seed``, tuned by the EST_* parameters of ``params``."""
        est = cls(seed)
        est.retune(params)
        return est

    def retune(self, params) -> None:
        self.pos_sigma_m = params["EST_NOISE_POS"]
        self.vel_sigma_mps = params["EST_NOISE_VEL"]
        self.att_sigma_rad = math.radians(params["EST_NOISE_ATT"])
        self.wind_tau_s = params["EST_WIND_TAU"]

    def _noise(self, sigma: float, n: int) -> list[float]:
        if sigma <= 0.0:
            return [0.0] * n
        return list(self._rng.normal(0.0, sigma, n))

    def update(self, sample: TruthSample, frame: LocalFrame) -> Estimate:
        roll, pitch, yaw = quat_to_euler(sample.q)
        if self.att_sigma_rad > 0.0:
            dr, dp, dy = self._noise(self.att_sigma_rad, 3)
            roll, pitch, yaw = roll + dr, pitch + dp, yaw + dy
        north, east, down = frame.to_ned(sample.lat_deg, sample.lon_deg, sample.alt_amsl_m)
        if self.pos_sigma_m > 0.0:
            dn, de, dd = self._noise(self.pos_sigma_m, 3)
            north, east, down = north + dn, east + de, down + dd
        vn, ve, vd = sample.vel_ned
        if self.vel_sigma_mps > 0.0:
            a, b, c = self._noise(self.vel_sigma_mps, 3)
            vn, ve, vd = vn + a, ve + b, vd + c
        tas = max(sample.true_airspeed, 0.0)
        horizontal_air = math.sqrt(max(tas * tas - vd * vd, 0.0))
        raw_wind = (vn - horizontal_air * math.cos(yaw), ve - horizontal_air * math.sin(yaw))
        if self._last_time is None:
            self._wind = list(raw_wind)  # no history: one sample is the best estimate there is
        else:
            dt = max(sample.time_s - self._last_time, 0.0)
            k = dt / (self.wind_tau_s + dt)
            self._wind = [w + k * (r - w) for w, r in zip(self._wind, raw_wind, strict=True)]
        self._last_time = sample.time_s
        air = (vn - self._wind[0], ve - self._wind[1], vd)
        u, v, w = ned_to_body(roll, pitch, yaw, air)
        norm = math.sqrt(u * u + v * v + w * w)
        if norm > 1e-6 and tas > 1e-6:
            u, v, w = u * tas / norm, v * tas / norm, w * tas / norm  # trust the measured airspeed
        alpha = math.atan2(w, u) if abs(u) > 1e-6 else 0.0
        beta = math.asin(max(-1.0, min(1.0, v / tas))) if tas > 1e-6 else 0.0
        state = VehicleState(
            time_s=sample.time_s,
            north_m=north,
            east_m=east,
            altitude_m=-down,
            velocity_ned_mps=(vn, ve, vd),
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=yaw,
            p_radps=sample.p,
            q_radps=sample.q_rate,
            r_radps=sample.r,
            airspeed_mps=tas,
            u_mps=u,
            v_mps=v,
            w_mps=w,
            alpha_rad=alpha,
            beta_rad=beta,
            course_rad=math.atan2(ve, vn) if math.hypot(vn, ve) > 0.1 else yaw,
        )
        lat, lon, alt = (
            frame.to_geodetic(north, east, down)
            if self.pos_sigma_m > 0.0
            else (sample.lat_deg, sample.lon_deg, sample.alt_amsl_m)
        )
        return Estimate(state, lat, lon, alt, (self._wind[0], self._wind[1], 0.0))
