"""A recorded flight as arrays, from standard MAVLink messages only (pure).

:func:`extract` takes messages in arrival order (live from the client, or from a tlog) and keeps
what the report needs. It uses the common and ardupilotmega messages any MAVLink vehicle sends, so a
tlog of another vehicle works too: GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD, NAV_CONTROLLER_OUTPUT,
MISSION_CURRENT, HOME_POSITION, CAMERA_FEEDBACK or CAMERA_TRIGGER, SERVO_OUTPUT_RAW or
HIL_ACTUATOR_CONTROLS, and the MISSION_ITEM_INT traffic of an upload or download (the mission).

Time is the vehicle's boot time (s), which in lockstep SITL is the simulated time; messages without
a time field take the last vehicle time seen, so the result does not depend on the wall clock.
Position and VFR_HUD samples carry the MISSION_CURRENT seq in force when they arrived (arrival
order decides, not time ties).
Angles are radians, lat/lon degrees, altitudes metres above home (positive up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mavwire.dialect import mav
from mavwire.hil import ELEVON_LEFT, ELEVON_RIGHT, SURFACE_FULL_SCALE_RAD, THROTTLE
from mavwire.mission import MissionItem

#: PWM range of SERVO_OUTPUT_RAW mapped to -1..1 (surfaces) and 0..1 (throttle)
PWM_MIN, PWM_MID, PWM_MAX = 1000.0, 1500.0, 2000.0


@dataclass
class Series:
    """Samples of some named fields against time (s)."""

    t: list[float] = field(default_factory=list)
    cols: dict[str, list[float]] = field(default_factory=dict)

    def add(self, t: float, **values: float) -> None:
        self.t.append(t)
        for key, value in values.items():
            self.cols.setdefault(key, []).append(value)

    def arrays(self) -> dict[str, np.ndarray]:
        out = {"t": np.asarray(self.t, dtype=float)}
        out.update({k: np.asarray(v, dtype=float) for k, v in self.cols.items()})
        return out

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class Trigger:
    """A camera shot: time (s), position (deg, m above home) and attitude (rad); from CAMERA_FEEDBACK
    also its time_usec (µs, as the vehicle stamped it), image index and altitude (m AMSL)."""

    t: float
    lat: float
    lon: float
    alt: float
    roll: float
    pitch: float
    yaw: float
    time_usec: int | None = None
    index: int | None = None
    alt_amsl: float | None = None


@dataclass
class Flight:
    """Everything the report uses, as arrays (see the module docstring for units)."""

    vehicle: tuple[int, int] | None
    home: tuple[float, float, float] | None  # lat deg, lon deg, alt m AMSL
    position: dict[str, np.ndarray]  # t, lat, lon, alt (above home), vn, ve, vd, seq
    attitude: dict[str, np.ndarray]  # t, roll, pitch, yaw
    hud: dict[str, np.ndarray]  # t, airspeed, groundspeed, throttle (0..1), alt, seq
    nav: dict[str, np.ndarray]  # t, xtrack, alt_error, aspd_error
    mission_current: dict[str, np.ndarray]  # t, seq, state
    actuators: dict[str, np.ndarray]  # t, right, left (rad), throttle (0..1)
    triggers: list[Trigger]
    mission: list[MissionItem]
    start_t: float | None
    end_t: float | None
    #: the last NAMED_VALUE_FLOAT value of each name the vehicle sent (the controller's figures)
    named_values: dict[str, float] = field(default_factory=dict)
    #: the TRMPC's x - z per MPC tick (DEBUG_FLOAT_ARRAY XZ_<AXIS>, autopilot/control/figures.py),
    #: per axis ("lon", "lat"): t (s, k), error (k x n, physical deviation units), bound (n: the
    #: h_F(e_j) the variant claims, from the last sample)
    tube_errors: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)


def named_value_name(msg) -> str:
    """A NAMED_VALUE_FLOAT's name as text (pymavlink gives bytes or str, NUL-padded)."""
    name = msg.name
    if isinstance(name, bytes):
        name = name.decode("ascii", "replace")
    return name.rstrip("\x00")


def _is_vehicle_heartbeat(msg) -> bool:
    return (
        msg.type != mav.MAV_TYPE_GCS
        and msg.autopilot != mav.MAV_AUTOPILOT_INVALID
        and msg.get_srcSystem() != 0
    )


class _MissionTraffic:
    """Rebuilds the last complete mission list seen on the link (upload or download)."""

    def __init__(self):
        self.count: int | None = None
        self.pending: dict[int, MissionItem] = {}
        self.complete: list[MissionItem] = []

    def feed(self, msg, kind: str) -> None:
        if getattr(msg, "mission_type", 0) != 0:
            return
        if kind == "MISSION_COUNT":
            self.count, self.pending = msg.count, {}
        elif kind == "MISSION_ITEM_INT" and self.count is not None:
            self.pending[msg.seq] = MissionItem.from_message(msg)
        elif kind == "MISSION_ACK" and msg.type == mav.MAV_MISSION_ACCEPTED and self.count is not None:
            if len(self.pending) == self.count:
                self.complete = [self.pending[i] for i in range(self.count)]
            self.count = None


def extract(messages) -> Flight:
    """Build a :class:`Flight` from messages in arrival order (any systems; the vehicle is the first
    non-GCS heartbeat's system)."""
    vehicle: tuple[int, int] | None = None
    now = 0.0
    home = None
    pos, att, hud, nav, cur, act = Series(), Series(), Series(), Series(), Series(), Series()
    feedback: list[Trigger] = []
    trigger_times: list[float] = []
    traffic = _MissionTraffic()
    start_t = end_t = None
    last_state = None
    seq = -1
    named: dict[str, float] = {}
    tube: dict[str, tuple[list[float], list[list[float]], list[float]]] = {}
    for msg in messages:
        kind = msg.get_type()
        src = msg.get_srcSystem()
        if kind.startswith("MISSION_") and kind in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK"):
            traffic.feed(msg, kind)
            continue
        if vehicle is None:
            if kind == "HEARTBEAT" and _is_vehicle_heartbeat(msg):
                vehicle = (src, msg.get_srcComponent())
            else:
                continue
        if src != vehicle[0]:
            continue
        if hasattr(msg, "time_boot_ms"):
            now = msg.time_boot_ms * 1e-3
        if kind == "GLOBAL_POSITION_INT":
            pos.add(
                now,
                lat=msg.lat * 1e-7,
                lon=msg.lon * 1e-7,
                alt=msg.relative_alt * 1e-3,
                vn=msg.vx * 1e-2,
                ve=msg.vy * 1e-2,
                vd=msg.vz * 1e-2,
                seq=seq,
            )
        elif kind == "ATTITUDE":
            att.add(now, roll=msg.roll, pitch=msg.pitch, yaw=msg.yaw)
        elif kind == "VFR_HUD":
            hud.add(
                now,
                airspeed=msg.airspeed,
                groundspeed=msg.groundspeed,
                throttle=msg.throttle / 100.0,
                alt=msg.alt,
                seq=seq,
            )
        elif kind == "NAV_CONTROLLER_OUTPUT":
            nav.add(now, xtrack=msg.xtrack_error, alt_error=msg.alt_error, aspd_error=msg.aspd_error)
        elif kind == "MISSION_CURRENT":
            state = getattr(msg, "mission_state", 0)
            seq = msg.seq
            cur.add(now, seq=msg.seq, state=state)
            if state == mav.MISSION_STATE_ACTIVE and start_t is None:
                start_t = now
            if (
                state == mav.MISSION_STATE_COMPLETE
                and last_state != mav.MISSION_STATE_COMPLETE
                and end_t is None
            ):
                end_t = now
            last_state = state
        elif kind == "HOME_POSITION":
            home = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
        elif kind == "CAMERA_FEEDBACK":
            feedback.append(
                Trigger(
                    now,
                    msg.lat * 1e-7,
                    msg.lng * 1e-7,
                    msg.alt_rel,
                    math.radians(msg.roll),
                    math.radians(msg.pitch),
                    math.radians(msg.yaw),
                    int(msg.time_usec),
                    int(msg.img_idx),
                    float(msg.alt_msl),
                )
            )
        elif kind == "CAMERA_TRIGGER":
            trigger_times.append(now)
        elif kind == "NAMED_VALUE_FLOAT":
            named[named_value_name(msg)] = float(msg.value)
        elif kind == "DEBUG_FLOAT_ARRAY":
            _tube_sample(tube, msg)
        elif kind == "SERVO_OUTPUT_RAW":
            act.add(
                now,
                right=_pwm_to_surface(msg.servo1_raw),
                left=_pwm_to_surface(msg.servo2_raw),
                throttle=_pwm_to_throttle(msg.servo4_raw),
            )
        elif kind == "HIL_ACTUATOR_CONTROLS":
            act.add(
                msg.time_usec * 1e-6,
                right=msg.controls[ELEVON_RIGHT] * SURFACE_FULL_SCALE_RAD,
                left=msg.controls[ELEVON_LEFT] * SURFACE_FULL_SCALE_RAD,
                throttle=msg.controls[THROTTLE],
            )
    position, attitude = pos.arrays(), att.arrays()
    triggers = feedback or _interpolate_triggers(trigger_times, position, attitude)
    return Flight(
        vehicle,
        home,
        position,
        attitude,
        hud.arrays(),
        nav.arrays(),
        cur.arrays(),
        act.arrays(),
        triggers,
        traffic.complete,
        start_t,
        end_t,
        named,
        {
            axis: {"t": np.asarray(t), "error": np.asarray(err), "bound": np.asarray(bound)}
            for axis, (t, err, bound) in tube.items()
        },
    )


def _tube_sample(tube: dict, msg) -> None:
    """One XZ_<AXIS> DEBUG_FLOAT_ARRAY into ``tube`` (axis -> times, errors, bound); others ignored,
    and so is a sample whose state count does not match its axis's earlier ones."""
    name = named_value_name(msg)
    n = int(msg.array_id)
    if not name.startswith("XZ_") or not 0 < n <= len(msg.data) // 2:
        return
    t, errors, bound = tube.setdefault(name[3:].lower(), ([], [], []))
    if errors and len(errors[0]) != n:
        return
    t.append(msg.time_usec * 1e-6)
    errors.append([float(v) for v in msg.data[:n]])
    bound[:] = [float(v) for v in msg.data[n : 2 * n]]


def _pwm_to_surface(pwm: float) -> float:
    return (pwm - PWM_MID) / (PWM_MAX - PWM_MID) * SURFACE_FULL_SCALE_RAD


def _pwm_to_throttle(pwm: float) -> float:
    return (pwm - PWM_MIN) / (PWM_MAX - PWM_MIN)


def _interpolate_triggers(times: list[float], position: dict, attitude: dict) -> list[Trigger]:
    """CAMERA_TRIGGER has no pose: take position and attitude interpolated at the shot time."""
    if not times or len(position["t"]) < 2 or len(attitude["t"]) < 2:
        return []
    t = np.asarray(times)
    yaw = np.unwrap(attitude["yaw"])
    return [
        Trigger(float(ti), *(float(v) for v in vals))
        for ti, *vals in zip(
            t,
            np.interp(t, position["t"], position["lat"]),
            np.interp(t, position["t"], position["lon"]),
            np.interp(t, position["t"], position["alt"]),
            np.interp(t, attitude["t"], attitude["roll"]),
            np.interp(t, attitude["t"], attitude["pitch"]),
            np.interp(t, attitude["t"], yaw),
            strict=True,
        )
    ]
