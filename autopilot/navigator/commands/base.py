"""The interface of a mission command family, in the style of ArduPilot's AP_Mission start/verify pair.

A NAV command is flown: :meth:`NavCommand.start` runs at the first guidance step the item is current
and returns the item's own state; :meth:`NavCommand.verify` runs every guidance step after that and
says what to fly and whether the item is done. A DO command runs once, when the mission sequence
reaches it (:meth:`DoCommand.run`). Each family validates its own items (:meth:`check`), so the
upload refuses what its handler could not run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.guidance import PathTarget
from mavwire.dialect import mav
from mavwire.mission import POSITION_FRAMES, MissionItem

ACCEPTED = mav.MAV_MISSION_ACCEPTED


@dataclass(frozen=True, slots=True)
class NavItem:
    """A mission item with its position in the home frame (north, east m; altitude m above home)."""

    item: MissionItem
    north_m: float
    east_m: float
    alt_m: float

    @property
    def point(self) -> tuple[float, float]:
        return (self.north_m, self.east_m)


@dataclass(frozen=True, slots=True)
class StepInput:
    """The aircraft at one guidance step: position (north, east m), altitude above home (m), ground
    course (rad), HIL time (s), the radii parameters WP_RADIUS and WP_LOITER_RAD (m), the ground
    speed (m/s) and the parameter store (take-off and landing read theirs; None in a bare test)."""

    position: tuple[float, float]
    alt_m: float
    course_rad: float
    time_s: float
    wp_radius_m: float
    loiter_radius_m: float
    ground_speed_mps: float = 0.0
    params: object = None


@dataclass(frozen=True, slots=True)
class Verdict:
    """What a NAV command answers each step: the target to fly (None: nothing), whether the item is
    done, the point the next leg starts from, and how a done item ends the mission: ``"end"`` (the
    mission is complete, loiter), ``"rtl"`` (complete, return to launch) or ``"landed"`` (complete,
    on the ground at rest: disarm); None continues."""

    target: PathTarget | None
    done: bool = False
    next_leg_from: tuple[float, float] | None = None
    finish: str | None = None


@dataclass
class DoEffects:
    """What DO commands asked for during one mission step (the last request of each kind wins)."""

    speed_mps: float | None = None
    camera_distance_m: float | None = None
    trigger_now: bool = False
    #: (servo number, PWM us) of each DO_SET_SERVO, in order
    servos: list[tuple[int, int]] = field(default_factory=list)
    terminate: bool = False


def check_position(item: MissionItem, here_allowed: bool) -> tuple[int, str]:
    """The checks of a command whose x, y, z are a position; ``here_allowed``: 0, 0 means 'here'."""
    cmd = item.command
    if item.frame not in POSITION_FRAMES:
        return (
            mav.MAV_MISSION_UNSUPPORTED_FRAME,
            f"item {item.seq}: frame {item.frame} unsupported for command {cmd}",
        )
    if not -900_000_000 <= item.x <= 900_000_000:
        return mav.MAV_MISSION_INVALID_PARAM5_X, f"item {item.seq}: latitude {item.x * 1e-7:g} out of range"
    if not -1_800_000_000 <= item.y <= 1_800_000_000:
        return mav.MAV_MISSION_INVALID_PARAM6_Y, f"item {item.seq}: longitude {item.y * 1e-7:g} out of range"
    if not math.isfinite(item.z) or not -1000.0 <= item.z <= 20000.0:
        return mav.MAV_MISSION_INVALID_PARAM7, f"item {item.seq}: altitude {item.z!r} out of range"
    if item.x == 0 and item.y == 0 and not here_allowed:
        return mav.MAV_MISSION_INVALID_PARAM5_X, f"item {item.seq}: position 0,0 for command {cmd}"
    return ACCEPTED, ""


class MissionCommand:
    """A family of MAV_CMD numbers one handler runs. ``positional``: x, y, z are a position the
    navigator places in the home frame; ``here_allowed``: a position 0, 0 means 'where the aircraft is'."""

    commands: frozenset[int] = frozenset()
    positional = False
    here_allowed = False

    def check(self, item: MissionItem) -> tuple[int, str]:
        """(MAV_MISSION_RESULT, reason) for one item on its own; reason '' when accepted."""
        if self.positional:
            return check_position(item, self.here_allowed)
        return ACCEPTED, ""

    def check_in_mission(self, index: int, items: list[MissionItem]) -> tuple[int, str]:
        """(MAV_MISSION_RESULT, reason) for item ``index`` against the whole list."""
        return ACCEPTED, ""


class NavCommand(MissionCommand):
    def start(self, run, nav: NavItem, step: StepInput):
        """The item's state at its first step (``run``: the mission run, for ``prev_point`` and
        ``ahead()``)."""
        return None

    def verify(self, run, nav: NavItem, state, step: StepInput) -> Verdict:
        raise NotImplementedError


class DoCommand(MissionCommand):
    def run(self, run, seq: int, item: MissionItem, effects: DoEffects) -> int | None:
        """Do the item; returns the seq to jump to, or None to go on with the next item."""
        raise NotImplementedError
