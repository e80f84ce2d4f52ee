"""PID baseline: successive loop closure (Beard & McLain ch. 6) with trim feed-forward.

course -> roll (PI, in the shared base, with the PID's own gains kp_course_pid / ki_course_pid),
roll -> aileron (PD about the steady turn's aileron), altitude -> pitch (PI), pitch -> elevator (PD),
airspeed -> throttle (PI).

Saturation handling: aileron and elevator stay within the design's split of the elevon travel
(artifact Limits: |elevator| + |aileron| <= the surface limit), so mixing never clips and neither
axis steals the other's travel. Every integrator has conditional-integration anti-windup: it
freezes while its loop's output, or the actuator that loop drives, is saturated in the direction
the error pushes (the altitude PI stops while the elevator is at its limit).

The roll loop feeds back roll and roll rate, as B&M's does, and the air-relative sideslip velocity
v through a washout (kv_slip, slip_washout_s): a rudderless flying wing's Dutch roll is left at a
damping ratio of about 0.1 by the roll PD alone, and in moderate turbulence it rang at +-100 deg/s
of yaw rate with the aileron saturated both ways. The washout lets a slow sideslip (a long gust)
through without a steady aileron against it, and the gain is the least that damps the Dutch roll to
the design's ratio (design/pid_gains.py), so gusts do not fill the aileron's travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.api import ActuatorCommand, Setpoint, VehicleState
from autopilot.control.artifact import Artifact
from autopilot.control.base import BaseController
from autopilot.control.bounds import BoxCounter


@dataclass(slots=True)
class SaturatingPI:
    """out = center + kp e + ki integral(e), clipped to [lo, hi].

    Anti-windup by conditional integration: the integral moves only while the unclipped output is
    inside [lo, hi], or the error drives it back inside, and while the actuator downstream is not
    saturated in the direction the error pushes (``blocked``: +1 it cannot go higher, -1 lower, 0
    free, in the sign of this PI's output).
    """

    kp: float
    ki: float
    lo: float
    hi: float
    integral: float = 0.0

    def step(self, err: float, dt: float, center: float, blocked: int = 0) -> float:
        unsat = center + self.kp * err + self.ki * (self.integral + err * dt)
        push = self.ki * err
        inside = (
            self.lo <= unsat <= self.hi or (unsat > self.hi and push < 0) or (unsat < self.lo and push > 0)
        )
        if inside and not (blocked > 0 and push > 0) and not (blocked < 0 and push < 0):
            self.integral += err * dt
        return min(max(center + self.kp * err + self.ki * self.integral, self.lo), self.hi)


class PidController(BaseController):
    """The PID baseline on the Controller protocol (api.py)."""

    name = "pid"

    def __init__(self, artifact: Artifact):
        super().__init__(artifact)
        self.gains = artifact.pid
        trim, lim = artifact.trim, artifact.limits
        g = self.gains
        # its own course PI: the shared one is matched to the MPC/LQR's roll loop
        self.course_pi.kp, self.course_pi.ki = g.kp_course_pid, g.ki_course_pid
        self._alt = SaturatingPI(
            g.kp_alt, g.ki_alt, trim.theta_rad - g.pitch_dev_limit_rad, trim.theta_rad + g.pitch_dev_limit_rad
        )
        self._speed = SaturatingPI(g.kp_speed, g.ki_speed, lim.throttle_min, lim.throttle_max)
        #: +1 / -1 when the last elevator command sat at its upper / lower limit (rad sign), else 0
        self._elevator_sat = 0
        #: the setpoint's pitch_rad at this tick (None: the altitude PI gives the pitch reference)
        self._pitch_hold: float | None = None
        #: the sideslip velocity's low-passed part (m/s) the damper's washout removes; None until set
        self._slip_lp: float | None = None
        #: X and U violations at the MPC's rate, the figures the TRMPC reports (bounds.py)
        self.bounds = BoxCounter(artifact)
        self.status.axes = self.bounds.figures

    def step(self, state: VehicleState, setpoint: Setpoint) -> ActuatorCommand:
        self._pitch_hold = setpoint.pitch_rad
        return super().step(state, setpoint)

    def _reset_inner(self) -> None:
        self._alt.integral = 0.0
        self._speed.integral = 0.0
        self._elevator_sat = 0
        self._slip_lp = None
        self.bounds.reset()
        self.status.axes = self.bounds.figures

    def _washed_out_slip(self, v_mps: float, dt: float) -> float:
        """v minus its first-order low-pass with time constant slip_washout_s (m/s)."""
        if self._slip_lp is None:
            self._slip_lp = v_mps
        self._slip_lp += (v_mps - self._slip_lp) * min(dt / self.gains.slip_washout_s, 1.0)
        return v_mps - self._slip_lp

    def _inner(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> tuple[float, float, float]:
        g, trim, lim = self.gains, self.artifact.trim, self.artifact.limits
        # The steady turn's aileron scales with sin(phi) (gravity's side component), not with phi.
        aileron_demand = (
            g.aileron_per_roll * math.sin(roll_ref)
            + g.kp_roll * (roll_ref - state.roll_rad)
            - g.kd_roll * state.p_radps
            + g.kv_slip * self._washed_out_slip(state.v_mps, dt)
        )
        aileron = min(max(aileron_demand, -lim.aileron_max_rad), lim.aileron_max_rad)
        # the elevator moves with the pitch reference by the sign of kp_pitch: a saturated elevator
        # blocks the altitude PI in the direction of (saturation sign) x sign(kp_pitch)
        blocked = self._elevator_sat * (1 if g.kp_pitch > 0 else -1)
        if self._pitch_hold is not None:  # the setpoint's pitch (climb-out, flare) wins over altitude
            pitch_ref = self._pitch_hold
        else:
            pitch_ref = self._alt.step(altitude_ref - state.altitude_m, dt, trim.theta_rad, blocked)
        unclipped = (
            trim.elevator_rad + g.kp_pitch * (pitch_ref - state.pitch_rad) - g.kd_pitch * state.q_radps
        )
        lo, hi = lim.elevator_min_rad, lim.elevator_max_rad
        elevator = min(max(unclipped, lo), hi)
        self._elevator_sat = 1 if unclipped > hi else -1 if unclipped < lo else 0
        throttle = self._speed.step(airspeed_ref - state.airspeed_mps, dt, trim.throttle)
        self.bounds.observe(state, throttle, unclipped, aileron_demand)
        return throttle, elevator, aileron
