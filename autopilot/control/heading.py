"""Course-hold PI (Beard & McLain ch. 6.2): course error -> roll reference, with anti-windup.

Shared by every controller (PID, LQR and TRMPC all take their roll reference from it), as in the
paper, where the heading angle is held by a PID around the TRMPC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle (rad) into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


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
    ) -> float:
        """Roll reference (rad) for one tick of dt_s seconds; feedforward_rad is added before clipping
        to the smaller of roll_limit_rad and limit_rad (the guidance law's bank limit, rad)."""
        limit = min(self.roll_limit_rad, limit_rad)
        err = wrap_pi(course_ref_rad - course_rad)
        unsat = feedforward_rad + self.kp * err + self.ki * self.integral
        pushing_out = (unsat > limit and err > 0) or (unsat < -limit and err < 0)
        if abs(err) < self.zone_rad and abs(feedforward_rad) < self.turn_zone_rad and not pushing_out:
            self.integral += err * dt_s
        out = feedforward_rad + self.kp * err + self.ki * self.integral
        return min(max(out, -limit), limit)
