"""State estimation: the plant's ground truth (HIL_STATE_QUATERNION), optionally with sensor noise.

:class:`Estimator` is the interface; :class:`TruthEstimator` is the first implementation, and a
sensor-fusion estimator (reading HIL_SENSOR and HIL_GPS) can replace it behind the same ``update``.

The truth message carries no angle of attack or sideslip, so they come from the air-relative
velocity: ground velocity minus a wind estimate, rotated into the body frame. The horizontal wind
estimate is a first-order low-pass of (ground velocity - true airspeed along the heading); the
vertical wind is taken as zero.

The sideslip velocity v is read off the lateral accelerometer instead, where the design gives the
airframe's side force (artifact.SideForce) and the message its specific force and indicated
airspeed: the air-relative velocity above lags every gust by the wind filter's time constant, and in
moderate turbulence its v was off by 1.3 m/s RMS (twice the true sideslip's RMS, 5 m/s at worst).
A lateral MPC told of a 4.5 m/s sideslip that was not there held the wings level against a roll
reference of -31 deg through a turn, 32 m past the lane (issue 10). The accelerometer's v matches the
plant's within 0.04 m/s RMS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.artifact import SideForce
from autopilot.geo import LocalFrame


@dataclass(frozen=True, slots=True)
class TruthSample:
    """The fields of one HIL_STATE_QUATERNION in SI units.

    q: attitude quaternion (w, x, y, z), body FRD w.r.t. NED; rates rad/s; lat/lon deg; alt m AMSL;
    vel_ned: m/s; true_airspeed: m/s; time_s: HIL time; ind_airspeed: m/s (equivalent airspeed, as
    the plant sends it; 0: not known); accel_body: body FRD specific force, m/s^2 (None: not known).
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
    ind_airspeed: float = 0.0
    accel_body: tuple[float, float, float] | None = None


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


#: ISA sea-level density (kg/m^3): the indicated (equivalent) airspeed's reference
SEA_LEVEL_DENSITY_KGPM3 = 1.225
#: below this true airspeed (m/s) the side force says nothing (on the ground, at launch)
SIDESLIP_MIN_AIRSPEED_MPS = 3.0
#: the largest sideslip angle (rad) the linear side-force model is read to
SIDESLIP_MAX_RAD = math.radians(30.0)


def sideslip_velocity(
    side_force: SideForce,
    accel_y_mps2: float,
    ind_airspeed_mps: float,
    tas_mps: float,
    p_radps: float,
    r_radps: float,
) -> float | None:
    """The air-relative body-y velocity v (m/s) that the body-y specific force ``accel_y_mps2``
    (m/s^2) implies, inverting SideForce's a_y = (qbar / V) (per_v v + per_p p + per_r r) with
    qbar = rho_0 EAS^2 / 2; within +-V sin(SIDESLIP_MAX_RAD). None where it says nothing: no
    indicated airspeed, below SIDESLIP_MIN_AIRSPEED_MPS or an airframe without side force."""
    if tas_mps < SIDESLIP_MIN_AIRSPEED_MPS or ind_airspeed_mps <= 0.0 or side_force.per_v_m2pkg == 0.0:
        return None
    qbar_per_v = 0.5 * SEA_LEVEL_DENSITY_KGPM3 * ind_airspeed_mps * ind_airspeed_mps / tas_mps
    v = (
        accel_y_mps2 / qbar_per_v - side_force.per_p_m3pkg * p_radps - side_force.per_r_m3pkg * r_radps
    ) / side_force.per_v_m2pkg
    bound = tas_mps * math.sin(SIDESLIP_MAX_RAD)
    return min(max(v, -bound), bound)


class TruthEstimator:
    """Ground truth plus zero-mean Gaussian noise (standard deviations in SI units; 0 = none),
    drawn from a numpy Generator seeded with ``seed``; ``side_force``: the airframe's, for the
    sideslip from the accelerometer (None: v from the wind estimate alone)."""

    def __init__(
        self,
        seed: int = 0,
        pos_sigma_m: float = 0.0,
        vel_sigma_mps: float = 0.0,
        att_sigma_rad: float = 0.0,
        wind_tau_s: float = 5.0,
        side_force: SideForce | None = None,
    ) -> None:
        self._rng = np.random.default_rng(seed)
        self.pos_sigma_m = pos_sigma_m
        self.vel_sigma_mps = vel_sigma_mps
        self.att_sigma_rad = att_sigma_rad
        self.wind_tau_s = wind_tau_s
        self.side_force = side_force
        self._wind = [0.0, 0.0]
        self._last_time: float | None = None

    @classmethod
    def from_params(cls, seed: int, params, side_force: SideForce | None = None) -> TruthEstimator:
        """Seeded with ``seed``, tuned by the EST_* parameters of ``params``."""
        est = cls(seed, side_force=side_force)
        est.retune(params)
        return est

    def retune(self, params) -> None:
        self.pos_sigma_m = params["EST_NOISE_POS"]
        self.vel_sigma_mps = params["EST_NOISE_VEL"]
        self.att_sigma_rad = math.radians(params["EST_NOISE_ATT"])
        self.wind_tau_s = params["EST_WIND_TAU"]

    def _sideslip(self, sample: TruthSample, tas: float) -> float | None:
        if self.side_force is None or sample.accel_body is None:
            return None
        return sideslip_velocity(
            self.side_force, sample.accel_body[1], sample.ind_airspeed, tas, sample.p, sample.r
        )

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
        measured = self._sideslip(sample, tas)
        if measured is not None:  # v from the side force; u and w keep their ratio and the airspeed
            along = math.hypot(u, w)
            scale = math.sqrt(max(tas * tas - measured * measured, 0.0)) / along if along > 1e-6 else 0.0
            u, v, w = u * scale, measured, w * scale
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
