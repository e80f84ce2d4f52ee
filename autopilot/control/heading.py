"""Course-hold PI (Beard & McLain ch. 6.2): course error -> roll reference, with anti-windup.

Shared by every controller (PID, LQR and TRMPC all take their roll reference from it), as in the
paper, where the heading angle is held by a PID around the TRMPC.

The course responds to roll as chi' = (g / V_g) tan(phi), so a loop designed in still air (V_g = V_a)
has V_a / V_g times its bandwidth in a head wind: at 8 m/s against 13.5 m/s that is x2.5, past the
roll loop's, and the loop rang at +-33 deg of roll until a gust turned the aircraft through a full
circle (issue 10). B&M's gains are proportional to V_g (kp = 2 zeta omega V_g / g, ki = omega^2 V_g / g):
:func:`ground_speed_scale` gives the factor V_g / V_design, never above 1 (a tail wind keeps the gains
the design was checked with) and never below GROUND_SPEED_SCALE_MIN (a wind near the airspeed leaves
the loop some authority).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: smallest factor on the course gains (a ground speed of 0.3 x the design airspeed or less)
GROUND_SPEED_SCALE_MIN = 0.3


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle (rad) into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def ground_speed_scale(ground_speed_mps: float, design_airspeed_mps: float) -> float:
    """Factor (-) on the course PI's gains at ``ground_speed_mps`` for gains designed at
    ``design_airspeed_mps`` in still air (m/s): V_g / V_design within [GROUND_SPEED_SCALE_MIN, 1]."""
    if not design_airspeed_mps > 0.0:
        return 1.0
    return min(max(ground_speed_mps / design_airspeed_mps, GROUND_SPEED_SCALE_MIN), 1.0)


@dataclass(slots=True)
class CoursePI:
    """phi_c = kp * e + ki * integral(e), e = wrap(chi_c - chi), clipped to +-roll_limit_rad.

    kp (rad roll / rad course), ki (1/s), roll_limit_rad (rad). Anti-windup: the integrator only moves
    inside zone_rad of course error and while the roll feed-forward is below turn_zone_rad (a large
    course change or a turn is a transient, not an offset to learn: learnt in a turn, it is carried
    onto the straight after it and pushes the aircraft off the lane), and while the output is not
    saturated or the error drives it back out of saturation.
    """

    kp: float
    ki: float
    roll_limit_rad: float
    zone_rad: float = 0.2
    turn_zone_rad: float = 0.035
    integral: float = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def step(
        self,
        course_ref_rad: float,
        course_rad: float,
        dt_s: float,
        feedforward_rad: float = 0.0,
        limit_rad: float = math.pi / 2.0,
        gain_scale: float = 1.0,
    ) -> float:
        """Roll reference (rad) for one tick of dt_s seconds; feedforward_rad is added before clipping
        to the smaller of roll_limit_rad and limit_rad (the guidance law's bank limit, rad).
        gain_scale: factor on kp and ki (:func:`ground_speed_scale`); the integral accumulates the
        scaled error, so a change of ground speed does not step the integral's output."""
        limit = min(self.roll_limit_rad, limit_rad)
        err = wrap_pi(course_ref_rad - course_rad)
        unsat = feedforward_rad + gain_scale * self.kp * err + self.ki * self.integral
        pushing_out = (unsat > limit and err > 0) or (unsat < -limit and err < 0)
        if abs(err) < self.zone_rad and abs(feedforward_rad) < self.turn_zone_rad and not pushing_out:
            self.integral += gain_scale * err * dt_s
        out = feedforward_rad + gain_scale * self.kp * err + self.ki * self.integral
        return min(max(out, -limit), limit)
