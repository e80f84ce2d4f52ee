"""The phases of a take-off and a landing, and the path target that carries one.

A take-off or landing asks more of the stages after the navigator than a path and an altitude: the
vehicle holds the aircraft on the ground (no controller: the plant rests or slides), gives full
power for the launch, honours a pitch (climb-out, flare), an airspeed (the approach's) and a
throttle cut (flare, roll-out), leaves out the envelope's height floor and speed recovery near the
ground, and reports the landed state (EXTENDED_SYS_STATE) from the phase.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from autopilot.guidance import PathTarget


class Phase(enum.Enum):
    LAUNCH = "launch"  # on the ground, full power: the launcher fires (docs/hil-link.md)
    CLIMB = "climb"  # launched: climb-out at the item's pitch to its altitude
    APPROACH = "approach"  # down the glide path to the land point
    FLARE = "flare"  # throttle off, pitch up, the sink slowed
    ROLLOUT = "rollout"  # touched down: sliding on the belly, throttle off
    LANDED = "landed"  # at rest after a landing


#: phases that report MAV_LANDED_STATE_TAKEOFF / _LANDING
TAKING_OFF = frozenset({Phase.LAUNCH, Phase.CLIMB})
LANDING = frozenset({Phase.APPROACH, Phase.FLARE, Phase.ROLLOUT})
#: phases on the ground: at rest, or sliding on the belly (a stop there is no crash)
ON_GROUND = frozenset({Phase.LAUNCH, Phase.ROLLOUT, Phase.LANDED})
#: phases in which no controller flies: the vehicle commands the actuators itself (in the roll-out the
#: controller keeps the attitude it touched down with: neutral surfaces would pitch the nose down)
NO_CONTROLLER = frozenset({Phase.LAUNCH, Phase.LANDED})
#: phases with the throttle off whatever the controller asks
THROTTLE_OFF = frozenset({Phase.FLARE, Phase.ROLLOUT, Phase.LANDED})


@dataclass(frozen=True, slots=True)
class PhaseTarget(PathTarget):
    """A path target flown in a take-off or landing ``phase``; ``pitch_rad``: the pitch to hold
    instead of the altitude loop's (None: fly ``alt_m``); ``airspeed_mps``: the phase's airspeed
    reference (None: the mission's)."""

    phase: Phase = Phase.CLIMB
    pitch_rad: float | None = None
    airspeed_mps: float | None = None
