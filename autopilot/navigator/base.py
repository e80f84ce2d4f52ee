"""What a navigator mode is, and the narrow output the navigator gives the vehicle.

A mode turns its state into a path target for guidance: :meth:`NavMode.enter` when the vehicle
switches to it (anchored at the aircraft's state then), :meth:`NavMode.step` at every guidance step.
Positions are (north, east) metres in the home NED frame, altitudes metres above home.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from autopilot.guidance import PathTarget


@dataclass(frozen=True, slots=True)
class Here:
    """The aircraft as a mode sees it on entry (before the first estimate: home at RTL_ALT), and the
    estimated wind then (north, east m/s, the way the air moves)."""

    position: tuple[float, float]
    alt_m: float
    course_rad: float
    wind_ne_mps: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, slots=True)
class ItemReached:
    """Mission item ``seq`` is done (MISSION_ITEM_REACHED)."""

    seq: int


@dataclass(frozen=True, slots=True)
class CurrentChanged:
    """The current mission item or the mission state changed (MISSION_CURRENT)."""


@dataclass(frozen=True, slots=True)
class Text:
    """A one-line message for the operator (STATUSTEXT, MAV_SEVERITY ``severity``)."""

    severity: int
    text: str


@dataclass(frozen=True, slots=True)
class Landed:
    """A landing came to rest: the vehicle disarms (the auto-disarm)."""


@dataclass(frozen=True, slots=True)
class Terminate:
    """A mission item asked for flight termination (autopilot/termination.py)."""


@dataclass
class NavStep:
    """The navigator's answer to an entry or a step: the path target (None: keep the one flown), the
    mode it asks the commander for next (None: stay), and its reports, in order."""

    target: PathTarget | None = None
    next_mode: int | None = None
    reports: list = field(default_factory=list)


class NavMode:
    """One flight mode's navigation. ``number``: the mode (ArduPlane custom-mode number, see
    autopilot/modes.py). One instance per navigator; it may keep state between steps."""

    number: int

    def enter(self, nav, here: Here) -> NavStep:
        raise NotImplementedError

    def step(self, nav, step) -> NavStep:
        """One guidance step (``step``: a StepInput); by default keep the path."""
        return NavStep()
