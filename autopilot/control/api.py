"""The narrow messages between guidance, control and the actuators.

Guidance hands the controller a :class:`Setpoint`; the estimator hands it a :class:`VehicleState`;
the controller answers with an :class:`ActuatorCommand` in elevon terms. Every controller
(TRMPC variants, PID successive loop closure, LQR) implements :class:`Controller`, so the autopilot
picks one by name and the rest of the flight software never knows which one flies.

Units are SI with angles in radians. Earth frame NED (north, east, down) with its origin at home;
body frame FRD. Altitude is metres above home, positive up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol


@dataclass(frozen=True, slots=True)
class VehicleState:
    """Estimated vehicle state at one board tick.

    The fields are those of the plant's truth record (sim.plant.Truth) by name and unit, so in-process
    tests and benchmarks convert one into the other field by field; the packages do not import each other.

    time_s: HIL time (s) -- the controller's only clock.
    north_m, east_m, altitude_m: position relative to home (altitude positive up).
    velocity_ned_mps: ground velocity (m/s, NED).
    roll_rad, pitch_rad, yaw_rad: Euler angles (3-2-1) of body FRD w.r.t. NED.
    p_radps, q_radps, r_radps: body angular rates.
    airspeed_mps: true airspeed.
    u_mps, v_mps, w_mps: air-relative velocity in the body frame.
    alpha_rad, beta_rad: angle of attack and sideslip.
    course_rad: ground course (atan2 of east and north ground velocity).
    """

    time_s: float
    north_m: float
    east_m: float
    altitude_m: float
    velocity_ned_mps: tuple[float, float, float]
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    p_radps: float
    q_radps: float
    r_radps: float
    airspeed_mps: float
    u_mps: float
    v_mps: float
    w_mps: float
    alpha_rad: float
    beta_rad: float
    course_rad: float


@dataclass(frozen=True, slots=True)
class Setpoint:
    """What guidance asks of control at one board tick.

    airspeed_mps: airspeed reference.
    altitude_m: altitude reference above home.
    course_rad: ground-course reference (north = 0, east = +pi/2); the heading PID turns it into a roll
        reference.
    roll_feedforward_rad: roll the path needs by itself (e.g. on a turn arc, atan(V^2 / (g R))); added to
        the heading PID's output.
    roll_limit_rad: the largest roll the course loop may ask (the guidance law's bank limit); the
        controller's own roll limit applies as well.
    pitch_rad: a pitch to hold instead of the altitude loop's (the take-off's climb-out, the landing
        flare), None: fly ``altitude_m``. The PID honours it; a controller without a pitch loop flies
        ``altitude_m``, which the navigator keeps consistent with it.
    """

    airspeed_mps: float
    altitude_m: float
    course_rad: float
    roll_feedforward_rad: float = 0.0
    roll_limit_rad: float = math.pi / 2.0
    pitch_rad: float | None = None


@dataclass(frozen=True, slots=True)
class ActuatorCommand:
    """Surface and throttle commands after elevon mixing.

    elevon_right_rad, elevon_left_rad: surface deflections, positive trailing edge down, each within
        the surface travel (mixing.SURFACE_LIMIT_RAD). Mixing (Beard & McLain):
        delta_e = (R + L) / 2, delta_a = (R - L) / 2.
    throttle: 0..1.
    """

    elevon_right_rad: float
    elevon_left_rad: float
    throttle: float


@dataclass(slots=True)
class AxisFigures:
    """What one MPC axis measured, counted at every MPC tick (not at board ticks).

    ticks: MPC ticks. tube_ticks: ticks at which a nominal prediction for this tick existed (every tick
    but the first and those right after a fallback); contained: those of them with x - z inside the
    variant's own error set, per state (the box hull of F for ``mayne`` and ``paper``, F_1 = W for
    ``chisci``, whose z0 = x makes the one-step error the quantity its stage-wise tightening bounds);
    worst_tube_ratio: the largest max_j |x_j - z_j| / f_j seen. x_violations: ticks with the measured
    deviation outside X (|x_j| > x_max_j for some j). u_violations: ticks whose demanded input (before
    the actuator clip) was outside U. soft_ticks: ticks whose plan needed slack (the hard QP, state and
    terminal constraints as hard, was infeasible; qp/problem.SLACK_TOL): the TRMPC flies its LQR law
    on those.
    fallbacks: ticks whose QP solve failed and the shifted previous plan flew. resets: ticks at which
    a nominal state was reset to the measurement (no variant resets since ``mayne`` chooses z0 in
    the QP; kept so stored figures keep their layout).
    """

    ticks: int = 0
    tube_ticks: int = 0
    contained: int = 0
    worst_tube_ratio: float = 0.0
    x_violations: int = 0
    u_violations: int = 0
    fallbacks: int = 0
    resets: int = 0
    soft_ticks: int = 0
    #: x - z per state at the last compared tick (empty when that tick had no prediction) and the
    #: bounds h_F(e_j) of the set the variant claims for it (empty for a controller without a tube);
    #: physical deviation units, the axis's state order (figures.TubeErrorLog puts them on the tlog)
    last_error: tuple[float, ...] = ()
    bound: tuple[float, ...] = ()

    @property
    def containment(self) -> float | None:
        """contained / tube_ticks, None before anything was measured."""
        return self.contained / self.tube_ticks if self.tube_ticks else None


@dataclass(slots=True)
class ControllerStatus:
    """Counters the autopilot reports in telemetry.

    qp_solves: QPs attempted; qp_fallbacks: QP solves that failed (the TRMPC then flies its shifted
    previous plan; its QP has soft state constraints, so it is never infeasible); last_solve_s:
    duration of the last QP solve as reported by the solver (s).
    axes: per-axis figures ("lon", "lat"): an MPC's, or a PID's or LQR's X and U counts with no tube
    measured (bounds.py); empty for a controller without an MPC design.
    """

    qp_solves: int = 0
    qp_fallbacks: int = 0
    last_solve_s: float = 0.0
    axes: dict[str, AxisFigures] = field(default_factory=dict)


class Controller(Protocol):
    """A pure control core: no clock reads, no I/O.

    ``step`` is called every board tick; a controller that runs slower inside (the TRMPC and LQR at
    the design's sample time ``ts_s``) schedules itself from ``state.time_s``.
    """

    name: str
    status: ControllerStatus

    def step(self, state: VehicleState, setpoint: Setpoint) -> ActuatorCommand: ...

    def reset(self) -> None: ...
