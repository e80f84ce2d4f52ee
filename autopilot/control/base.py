"""What every controller shares: the board-tick clock from ``state.time_s``, the course PI that makes
the roll reference (its gains scaled with the ground speed, heading.ground_speed_scale), elevon
mixing and a count of surface demands beyond the surface travel (mixing.SURFACE_LIMIT_RAD).

A concrete controller implements ``_inner``: airspeed, altitude and roll references in, throttle,
elevator and aileron (absolute, rad) out. ``step_attitude`` exposes that inner loop so roll steps can
be flown without the course loop.
"""

from __future__ import annotations

import math
import operator

from autopilot.control.api import ActuatorCommand, ControllerStatus, Setpoint, VehicleState
from autopilot.control.artifact import Artifact
from autopilot.control.heading import CoursePI, ground_speed_scale
from autopilot.control.mixing import SURFACE_LIMIT_RAD, mix, mix_unclipped

#: board period assumed on the first tick, before two timestamps exist (s)
DEFAULT_DT_S = 0.05


#: one C-level getter per record type: the record's slots as a tuple (``_finite`` runs every tick)
_SLOT_GETTERS: dict[type, operator.attrgetter] = {}


def _values(rec) -> tuple:
    if isinstance(rec, tuple):
        return rec
    get = _SLOT_GETTERS.get(type(rec))
    if get is None:
        get = _SLOT_GETTERS[type(rec)] = operator.attrgetter(*type(rec).__slots__)
    return get(rec)


def _finite(*records) -> bool:
    """True if every float in the given dataclasses / tuples is finite (None: an optional reference
    not given). One sum: a NaN or an infinity anywhere makes it non-finite (a magnitude near 1e308,
    which no vehicle state has, would too)."""
    total = 0.0
    for rec in records:
        for v in _values(rec):
            if v is None:
                continue
            total += sum(v) if isinstance(v, tuple) else v
    return math.isfinite(total)


class BaseController:
    """Common shell of the PID, LQR and TRMPC cores (pure: no clock reads, no I/O)."""

    name = "base"

    def __init__(self, artifact: Artifact):
        self.artifact = artifact
        self.status = ControllerStatus()
        self.course_pi = CoursePI(
            artifact.pid.kp_course, artifact.pid.ki_course, artifact.limits.roll_limit_rad
        )
        #: board ticks whose mixed surface demand exceeded the surface travel before clipping
        self.surface_clips = 0
        #: board ticks with a non-finite state or reference (the last good command was held)
        self.bad_inputs = 0
        self._last_time_s: float | None = None
        self._last_cmd = self._trim_command()

    def _trim_command(self) -> ActuatorCommand:
        t = self.artifact.trim
        right, left = mix(t.elevator_rad, t.aileron_rad)
        return ActuatorCommand(right, left, t.throttle)

    def reset(self) -> None:
        self.status = ControllerStatus()
        self.course_pi.reset()
        self.surface_clips = 0
        self.bad_inputs = 0
        self._last_time_s = None
        self._last_cmd = self._trim_command()
        self._reset_inner()

    def _dt(self, time_s: float) -> float:
        last, self._last_time_s = self._last_time_s, time_s
        if last is None or not (0.0 < time_s - last < 1.0):
            return DEFAULT_DT_S
        return time_s - last

    def step(self, state: VehicleState, setpoint: Setpoint) -> ActuatorCommand:
        if not _finite(state, setpoint):
            self.bad_inputs += 1
            return self._last_cmd
        dt = self._dt(state.time_s)
        ground_speed = math.hypot(state.velocity_ned_mps[0], state.velocity_ned_mps[1])
        roll_ref = self.course_pi.step(
            setpoint.course_rad,
            state.course_rad,
            dt,
            setpoint.roll_feedforward_rad,
            setpoint.roll_limit_rad,
            ground_speed_scale(ground_speed, self.artifact.trim.airspeed_mps),
        )
        return self._command(state, setpoint.airspeed_mps, setpoint.altitude_m, roll_ref, dt)

    def step_attitude(
        self, state: VehicleState, airspeed_ref_mps: float, altitude_ref_m: float, roll_ref_rad: float
    ) -> ActuatorCommand:
        """One board tick of the inner loops only (roll reference given directly, rad)."""
        if not _finite(state, (airspeed_ref_mps, altitude_ref_m, roll_ref_rad)):
            self.bad_inputs += 1
            return self._last_cmd
        return self._command(state, airspeed_ref_mps, altitude_ref_m, roll_ref_rad, self._dt(state.time_s))

    def _command(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> ActuatorCommand:
        out = self._inner(state, airspeed_ref, altitude_ref, roll_ref, dt)
        throttle, elevator, aileron = (float(v) for v in out)
        right_raw, left_raw = mix_unclipped(elevator, aileron)
        if max(abs(right_raw), abs(left_raw)) > SURFACE_LIMIT_RAD + 1e-9:
            self.surface_clips += 1
        right, left = mix(elevator, aileron)
        self._last_cmd = ActuatorCommand(right, left, min(max(throttle, 0.0), 1.0))
        return self._last_cmd

    def _inner(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> tuple[float, float, float]:
        raise NotImplementedError

    def _reset_inner(self) -> None:
        raise NotImplementedError


class RateGate:
    """Runs a slower loop from the board ticks: ``due(t)`` gives the elapsed period (s) when the loop
    should run at time t (s), else None. The first tick always runs, with the nominal period."""

    def __init__(self, period_s: float):
        self.period_s = period_s
        self._last: float | None = None

    def reset(self) -> None:
        self._last = None

    def due(self, time_s: float) -> float | None:
        if self._last is None or not (0.0 <= time_s - self._last < 1.0):
            self._last = time_s
            return self.period_s
        elapsed = time_s - self._last
        if elapsed < self.period_s - 1e-6:
            return None
        self._last = time_s
        return elapsed
