"""PID baseline: successive loop closure (Beard & McLain ch. 6) with trim feed-forward.

course -> roll (PI, in the shared base, with the PID's own gains kp_course_pid / ki_course_pid),
roll -> aileron (PD, with sideslip and yaw-rate augmentation), altitude -> pitch (PI), pitch ->
elevator (PD), airspeed -> throttle (PI). Every integrator has conditional-integration anti-windup: it
freezes while its loop's output is saturated in the direction the error pushes. The augmentation
damps the Dutch roll, which a tailless airframe without a rudder cannot damp by itself (a plain roll
PD loop leaves it lightly damped, and diverges on a weathercock-neutral wing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.api import VehicleState
from autopilot.control.artifact import Artifact
from autopilot.control.base import BaseController


@dataclass(slots=True)
class _PI:
    """out = center + kp e + ki integral(e), clipped to [lo, hi]; anti-windup by conditional integration."""

    kp: float
    ki: float
    lo: float
    hi: float
    integral: float = 0.0

    def step(self, err: float, dt: float, center: float) -> float:
        unsat = center + self.kp * err + self.ki * (self.integral + err * dt)
        if (
            self.lo <= unsat <= self.hi
            or (unsat > self.hi and self.ki * err < 0)
            or (unsat < self.lo and self.ki * err > 0)
        ):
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
        # its own course PI: the shared one is matched to the MPC/LQR's faster roll loop and rings on this one
        self.course_pi.kp, self.course_pi.ki = g.kp_course_pid, g.ki_course_pid
        self._alt = _PI(
            g.kp_alt, g.ki_alt, trim.theta_rad - g.pitch_dev_limit_rad, trim.theta_rad + g.pitch_dev_limit_rad
        )
        self._speed = _PI(g.kp_speed, g.ki_speed, lim.throttle_min, lim.throttle_max)

    def _reset_inner(self) -> None:
        self._alt.integral = 0.0
        self._speed.integral = 0.0

    def _inner(
        self, state: VehicleState, airspeed_ref: float, altitude_ref: float, roll_ref: float, dt: float
    ) -> tuple[float, float, float]:
        g, trim, lim = self.gains, self.artifact.trim, self.artifact.limits
        # Stability augmentation (v, r) about the steady turn at roll_ref: this tailless airframe has no
        # rudder, so without it the Dutch roll is barely damped and the sideslip rings.
        # The steady turn scales with sin(phi) (gravity's side component), not with phi itself.
        turn = math.sin(roll_ref)
        rest = (
            g.aileron_per_roll * turn
            - g.kd_roll * state.p_radps
            + g.kv_slip * (state.v_mps - g.v_per_roll * turn)
            + g.kr_yaw * (state.r_radps - g.r_per_roll * turn)
        )
        aileron = rest + g.kp_roll * (roll_ref - state.roll_rad)
        aileron = min(max(aileron, -lim.aileron_max_rad), lim.aileron_max_rad)
        pitch_ref = self._alt.step(altitude_ref - state.altitude_m, dt, trim.theta_rad)
        elevator = trim.elevator_rad + g.kp_pitch * (pitch_ref - state.pitch_rad) - g.kd_pitch * state.q_radps
        elevator = min(max(elevator, lim.elevator_min_rad), lim.elevator_max_rad)
        throttle = self._speed.step(airspeed_ref - state.airspeed_mps, dt, trim.throttle)
        return throttle, elevator, aileron
