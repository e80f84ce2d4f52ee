"""What a take-off or landing phase (autopilot/navigator/phases.py) changes after the navigator.

Pure rules the vehicle applies at each board tick: the setpoint a phase target asks (its pitch and
airspeed; the envelope's height floor and speed recovery left out, since a launch and a landing fly
below the floor and near the stall on purpose), the actuators where no controller flies (the launch:
full power; landed or at rest outside a take-off: throttle off, surfaces neutral) and the throttle cut
of the flare and the roll-out.
"""

from __future__ import annotations

import dataclasses

from autopilot.control.api import ActuatorCommand, Setpoint
from autopilot.navigator.phases import NO_CONTROLLER, TAKING_OFF, THROTTLE_OFF, Phase

LAUNCH_POWER = ActuatorCommand(0.0, 0.0, 1.0)
HELD_ON_GROUND = ActuatorCommand(0.0, 0.0, 0.0)


def phase_of(target) -> Phase | None:
    """The take-off or landing phase a path target is flown in (None: neither)."""
    return getattr(target, "phase", None)


def phase_setpoint(target, wanted: Setpoint, roll_max_rad: float) -> Setpoint:
    """``wanted`` with the phase target's pitch and airspeed and the bank capped at ``roll_max_rad``
    (ENV_ROLL_MAX, as outside a phase); a target without a phase: unchanged."""
    if phase_of(target) is None:
        return wanted
    airspeed = target.airspeed_mps if target.airspeed_mps is not None else wanted.airspeed_mps
    return dataclasses.replace(
        wanted,
        airspeed_mps=airspeed,
        pitch_rad=target.pitch_rad,
        roll_limit_rad=min(wanted.roll_limit_rad, roll_max_rad),
    )


def ground_command(phase: Phase | None, airborne: bool) -> ActuatorCommand | None:
    """The actuators when no controller flies: launching, landed, or at rest on the ground outside a
    take-off (no launch asked: it stays put). None: the controller flies."""
    if phase is Phase.LAUNCH:
        return LAUNCH_POWER
    if phase in NO_CONTROLLER or (not airborne and phase not in TAKING_OFF and phase is not Phase.ROLLOUT):
        return HELD_ON_GROUND
    return None


def cut_throttle(phase: Phase | None, command: ActuatorCommand) -> ActuatorCommand:
    """Throttle off in the flare and on the ground after a landing."""
    if phase in THROTTLE_OFF:
        return dataclasses.replace(command, throttle=0.0)
    return command
