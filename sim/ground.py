"""The ground under the aircraft and the launcher on it.

The ground is flat at home altitude (p_d = 0). The aircraft touches it with four belly points (body
FRD, metres from the centre of gravity): nose and tail on the centre line, and the two wing tips, all
``belly_depth_m`` below the centre of gravity, so it rests level on its belly. Each point in the ground
carries a normal force of a stiff damped spring (never pulling: a point leaving the ground lets go)
and Coulomb friction against its horizontal velocity, regularised below ``slip_mps`` so the
friction is a smooth damper at rest instead of a sign switch. The spring is sized by its heave
frequency and damping ratio on the airframe's mass, so it integrates stably at the plant's RK4
0.01 s step (the fastest ground mode, roll on the wing tips, stays well inside RK4's stability
region).

A touchdown (the first contact after the belly was clear of the ground) sinking faster than
``sink_max_mps``, faster over the ground than ``speed_max_mps``, nose down beyond ``pitch_min_rad`` or
banked beyond ``roll_max_rad`` is a crash; any other is a landing.

The launcher is a catapult rail (hand launch works the same way to the plant): it fires when the
aircraft rests on the ground, armed, with throttle at or above ``arm_throttle`` (what the autopilot's
HIL_ACTUATOR_CONTROLS say: the armed flag in ``mode`` and the throttle channel; docs/hil-link.md).
It accelerates the aircraft uniformly along a rail at ``rail_rad`` above the horizon, on the heading
it rests on, to ``speed_factor`` x the stall speed in ``stroke_s``, holding it at the rail's attitude
plus the incidence that trims at the launch speed; then it lets go.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.constants import g as GRAVITY

from sim.airframe import Airframe

# the ground vector the physics kernels read (sim.dynamics)
G_ON, G_K, G_C, G_MU, G_SLIP, G_SINK_MAX, G_SPEED_MAX, G_PITCH_MIN, G_ROLL_MAX, G_CLEAR = range(10)
G_POINTS = 10  # then x, y, z of each point
N_POINTS = 4
G_SIZE = G_POINTS + 3 * N_POINTS
#: the kernels' contact record: [0] 1 while touching, [1] why the last touchdown was a crash (CAUSE_*),
#: [2] 1 after a touchdown (a landing) the caller has not taken yet, [3..6] its sink rate and ground
#: speed (m/s), pitch and roll (rad) in the state before it
N_CONTACT = 7
CAUSE_NONE, CAUSE_SINK, CAUSE_SPEED, CAUSE_STEEP = 0, 1, 2, 3
CAUSES = {
    CAUSE_SINK: "ground contact (hard touchdown)",
    CAUSE_SPEED: "ground contact (touchdown too fast)",
    CAUSE_STEEP: "ground contact (touchdown too steep)",
}
#: no ground at all (offline trim and linearisation, which place the aircraft at p_d = 0)
NO_GROUND = np.zeros(G_SIZE)


@dataclass(frozen=True)
class GroundModel:
    """Belly contact of one airframe. Frequencies rad/s, speeds m/s, angles rad, lengths m."""

    belly_depth_m: float = 0.05
    heave_radps: float = 50.0
    damping_ratio: float = 0.5
    friction: float = 0.4
    slip_mps: float = 0.1
    sink_max_mps: float = 3.0
    speed_max_mps: float = 20.0
    pitch_min_rad: float = math.radians(-20.0)
    roll_max_rad: float = math.radians(35.0)
    #: the belly is clear of the ground (a later contact is a new touchdown) this far above it
    clear_m: float = 0.02

    def points(self, airframe: Airframe) -> np.ndarray:
        """The four contact points (4 x 3, body FRD m): nose, tail, right and left wing tip."""
        c, b, d = airframe.chord_m, airframe.span_m, self.belly_depth_m
        return np.array([[0.5 * c, 0.0, d], [-0.5 * c, 0.0, d], [0.0, 0.45 * b, d], [0.0, -0.45 * b, d]])

    def vector(self, airframe: Airframe) -> np.ndarray:
        """The kernels' ground vector (indices G_*) for ``airframe``."""
        m = airframe.mass_kg
        v = np.zeros(G_SIZE)
        v[G_ON] = 1.0
        v[G_K] = m * self.heave_radps**2 / N_POINTS
        v[G_C] = 2.0 * self.damping_ratio * m * self.heave_radps / N_POINTS
        v[G_MU] = self.friction
        v[G_SLIP] = self.slip_mps
        v[G_SINK_MAX] = self.sink_max_mps
        v[G_SPEED_MAX] = self.speed_max_mps
        v[G_PITCH_MIN] = self.pitch_min_rad
        v[G_ROLL_MAX] = self.roll_max_rad
        v[G_CLEAR] = self.clear_m
        v[G_POINTS:] = self.points(airframe).ravel()
        return v

    def rest_height_m(self, airframe: Airframe) -> float:
        """Height of the centre of gravity above the ground resting level on the four points (m)."""
        k = airframe.mass_kg * self.heave_radps**2
        return self.belly_depth_m - airframe.mass_kg * GRAVITY / k


@dataclass(frozen=True)
class Launcher:
    """The catapult: see the module docstring. Speeds m/s, times s, angles rad."""

    speed_factor: float = 1.3
    stroke_s: float = 0.5
    rail_rad: float = math.radians(10.0)
    arm_throttle: float = 0.5


def stall_speed(airframe: Airframe, altitude_amsl_m: float) -> float:
    """The lowest airspeed (m/s) at which ``airframe`` trims straight and level at ``altitude_amsl_m``
    with its elevons within their travel and throttle at most full (a 2 m/s grid from 4 m/s, then
    bisection to 0.05 m/s)."""
    from sim.trim import TrimError, trim

    def trims(v: float) -> bool:
        try:
            trim(airframe, airspeed=v, altitude=altitude_amsl_m)
        except TrimError:
            return False
        return True

    # the first trimmable speed on a coarse grid (too fast runs out of throttle), then bisect below it
    hi = next((v for v in np.arange(4.0, 40.0, 2.0) if trims(float(v))), None)
    if hi is None:
        raise ValueError(f"{airframe.name} trims level at no speed from 4 to 40 m/s: no stall speed")
    lo = hi - 2.0
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if trims(mid) else (mid, hi)
    return hi
