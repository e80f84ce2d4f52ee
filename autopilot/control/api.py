"""The narrow messages between guidance, control and the actuators.

Guidance hands the controller a :class:`Setpoint`; the estimator hands it a :class:`VehicleState`;
the controller answers with an :class:`ActuatorCommand` in elevon terms. Every controller
(TRMPC variants, PID successive loop closure, LQR) implements :class:`Controller`, so the autopilot
picks one by name and the rest of the flight software never knows which one flies.

Units are SI with angles in radians. Earth frame NED (north, east, down) with its origin at home;
body frame FRD. Altitude is metres above home, positive up.
"""

from __future__ import annotations

from dataclasses import dataclass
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
    """

    airspeed_mps: float
    altitude_m: float
    course_rad: float
    roll_feedforward_rad: float = 0.0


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
class ControllerStatus:
    """Counters the autopilot reports in telemetry.

    qp_solves: QPs attempted; qp_fallbacks: QPs that failed or were infeasible and fell back to the tube
    feedback / LQR law; last_solve_s: duration of the last QP solve as reported by the solver (s).
    """

    qp_solves: int = 0
    qp_fallbacks: int = 0
    last_solve_s: float = 0.0


class Controller(Protocol):
    """A pure control core: no clock reads, no I/O.

    ``step`` is called every board tick; a controller that runs slower inside (the TRMPC and LQR at
    the design's sample time ``ts_s``) schedules itself from ``state.time_s``.
    """

    name: str
    status: ControllerStatus

    def step(self, state: VehicleState, setpoint: Setpoint) -> ActuatorCommand: ...

    def reset(self) -> None: ...
