"""Test helper: fly a controller core against the in-process nonlinear plant (no MAVLink)."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.mixing import unmix


def to_state(t) -> VehicleState:
    """sim.plant.Truth -> the controller's VehicleState (same fields, same units)."""
    return VehicleState(**{f.name: getattr(t, f.name) for f in fields(VehicleState)})


def trim_state(trim, **changes) -> VehicleState:
    """The level trim state of a design's ``trim`` (artifact.Trim) at 100 m heading north, with
    ``changes`` (VehicleState fields)."""
    base = VehicleState(
        time_s=0.0,
        north_m=0.0,
        east_m=0.0,
        altitude_m=100.0,
        velocity_ned_mps=(trim.airspeed_mps, 0.0, 0.0),
        roll_rad=0.0,
        pitch_rad=trim.theta_rad,
        yaw_rad=0.0,
        p_radps=0.0,
        q_radps=0.0,
        r_radps=0.0,
        airspeed_mps=trim.airspeed_mps,
        u_mps=trim.u_mps,
        v_mps=0.0,
        w_mps=trim.w_mps,
        alpha_rad=trim.alpha_rad,
        beta_rad=0.0,
        course_rad=0.0,
    )
    return replace(base, **changes)


def fly_attitude(
    ctrl,
    plant,
    seconds: float,
    airspeed_ref: float,
    altitude_ref: float,
    roll_ref: float,
    board_dt: float = 0.05,
) -> dict[str, np.ndarray]:
    """Fly the inner loops for ``seconds``; returns logs of time, outputs, state deviations and commands."""
    log = {
        k: []
        for k in (
            "t",
            "airspeed",
            "altitude",
            "roll",
            "elevator",
            "aileron",
            "throttle",
            "x_lon",
            "x_lat",
            "surface_raw",
        )
    }
    trim = ctrl.artifact.trim
    for _ in range(int(round(seconds / board_dt))):
        s = to_state(plant.truth)
        cmd = ctrl.step_attitude(s, airspeed_ref, altitude_ref, roll_ref)
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=board_dt)
        de, da = unmix(cmd.elevon_right_rad, cmd.elevon_left_rad)
        x_lon = (s.u_mps - trim.u_mps, s.alpha_rad - trim.alpha_rad, s.pitch_rad - trim.theta_rad, s.q_radps)
        x_lat = (s.v_mps, s.p_radps, s.r_radps, s.roll_rad)
        for k, v in zip(
            log,
            (
                s.time_s,
                s.airspeed_mps,
                s.altitude_m,
                s.roll_rad,
                de,
                da,
                cmd.throttle,
                x_lon,
                x_lat,
                max(abs(cmd.elevon_right_rad), abs(cmd.elevon_left_rad)),
            ),
            strict=True,
        ):
            log[k].append(v)
    assert not plant.truth.crashed
    return {k: np.asarray(v) for k, v in log.items()}


def settling_time(t: np.ndarray, y: np.ndarray, target: float, band: float) -> float:
    """First time after which |y - target| <= band holds to the end (inf if it never settles)."""
    outside = np.nonzero(np.abs(y - target) > band)[0]
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(y) - 1:
        return math.inf
    return float(t[outside[-1] + 1])
