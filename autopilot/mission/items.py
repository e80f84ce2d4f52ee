"""Mission items as the wire carries them, and their validation.

Items are stored verbatim (every field as uploaded); positions stay in the MISSION_ITEM_INT integer
form (degrees * 1e7) and altitude in metres in the item's frame.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

# MAV_MISSION_RESULT
ACCEPTED = 0
ERROR = 1
UNSUPPORTED_FRAME = 2
UNSUPPORTED = 3
NO_SPACE = 4
INVALID_PARAM1 = 6
INVALID_PARAM2 = 7
INVALID_PARAM3 = 8
INVALID_PARAM5_X = 10
INVALID_PARAM6_Y = 11
INVALID_PARAM7 = 12
INVALID_SEQUENCE = 13
DENIED = 14

MAX_ITEMS = 2000

# MAV_CMD values the navigator flies
NAV_WAYPOINT = 16
NAV_LOITER_UNLIM = 17
NAV_LOITER_TURNS = 18
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_DELAY = 93
DO_JUMP = 177
DO_CHANGE_SPEED = 178
DO_SET_CAM_TRIGG_DIST = 206

#: NAV commands with a position
POSITIONAL = frozenset(
    {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF}
)
#: every NAV command the navigator knows; other commands below 80 are NAV commands it cannot fly
NAV_KNOWN = POSITIONAL | {NAV_RETURN_TO_LAUNCH, NAV_DELAY}
_NAV_RANGE_END = 80  # MAV_CMD numbers below this (and 93/94/95) are NAV commands
_OTHER_NAV = frozenset({84, 85, 94, 95})

# MAV_FRAME values with a position (the INT variants carry the same meaning)
FRAME_GLOBAL = frozenset({0, 5})
FRAME_RELATIVE = frozenset({3, 6})
FRAME_TERRAIN = frozenset({10, 11})
POSITION_FRAMES = FRAME_GLOBAL | FRAME_RELATIVE | FRAME_TERRAIN
FRAME_MISSION = 2


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MISSION_ITEM_INT's fields. x, y: latitude, longitude in degrees * 1e7; z: altitude (m)
    in ``frame``."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7

    def to_dict(self) -> dict:
        d = asdict(self)
        for key in ("param1", "param2", "param3", "param4", "z"):
            if math.isnan(d[key]):
                d[key] = None  # JSON has no NaN
        return d

    @classmethod
    def from_dict(cls, d: dict) -> MissionItem:
        nan = float("nan")
        return cls(
            int(d["seq"]),
            int(d["frame"]),
            int(d["command"]),
            int(d["current"]),
            int(d["autocontinue"]),
            *(nan if d[k] is None else float(d[k]) for k in ("param1", "param2", "param3", "param4")),
            int(d["x"]),
            int(d["y"]),
            nan if d["z"] is None else float(d["z"]),
        )


def is_nav(command: int) -> bool:
    return command < _NAV_RANGE_END or command in _OTHER_NAV or command == NAV_DELAY


def check_item(item: MissionItem) -> tuple[int, str]:
    """Validate one item on its own. Returns (MAV_MISSION_RESULT, reason); reason is '' if accepted.

    DO/condition commands the navigator does not know are accepted (run as done at once); NAV
    commands it cannot fly are UNSUPPORTED.
    """
    cmd = item.command
    if is_nav(cmd) and cmd not in NAV_KNOWN:
        return UNSUPPORTED, f"item {item.seq}: NAV command {cmd} is not supported"
    if cmd in POSITIONAL:
        if item.frame not in POSITION_FRAMES:
            return UNSUPPORTED_FRAME, f"item {item.seq}: frame {item.frame} unsupported for command {cmd}"
        if not -900_000_000 <= item.x <= 900_000_000:
            return INVALID_PARAM5_X, f"item {item.seq}: latitude {item.x * 1e-7:g} out of range"
        if not -1_800_000_000 <= item.y <= 1_800_000_000:
            return INVALID_PARAM6_Y, f"item {item.seq}: longitude {item.y * 1e-7:g} out of range"
        if not math.isfinite(item.z) or not -1000.0 <= item.z <= 20000.0:
            return INVALID_PARAM7, f"item {item.seq}: altitude {item.z!r} out of range"
        if cmd == NAV_TAKEOFF and item.x == 0 and item.y == 0:
            pass  # a take-off here: no position needed
        elif item.x == 0 and item.y == 0 and cmd != NAV_LAND:
            return INVALID_PARAM5_X, f"item {item.seq}: position 0,0 for command {cmd}"
    if cmd == NAV_WAYPOINT and math.isfinite(item.param2) and item.param2 < 0:
        return INVALID_PARAM2, f"item {item.seq}: acceptance radius {item.param2:g} is negative"
    if cmd in (NAV_LOITER_TURNS, NAV_LOITER_TIME) and not (math.isfinite(item.param1) and item.param1 >= 0):
        return INVALID_PARAM1, f"item {item.seq}: loiter turns/time {item.param1!r} invalid"
    if cmd == DO_CHANGE_SPEED and math.isfinite(item.param2) and item.param2 != -1 and item.param2 < 0:
        return INVALID_PARAM2, f"item {item.seq}: speed {item.param2:g} invalid"
    if cmd == DO_SET_CAM_TRIGG_DIST and not (math.isfinite(item.param1) and item.param1 >= 0):
        return INVALID_PARAM1, f"item {item.seq}: trigger distance {item.param1!r} invalid"
    return ACCEPTED, ""


def check_mission(items: list[MissionItem]) -> tuple[int, str]:
    """Validate a complete mission (each item, then the references between items)."""
    if len(items) > MAX_ITEMS:
        return NO_SPACE, f"{len(items)} items exceed the {MAX_ITEMS}-item store"
    for index, item in enumerate(items):
        if item.seq != index:
            return INVALID_SEQUENCE, f"item at position {index} has seq {item.seq}"
        result, reason = check_item(item)
        if result != ACCEPTED:
            return result, reason
        if item.command == DO_JUMP:
            target = item.param1
            if not math.isfinite(target) or target != int(target) or not 0 <= target < len(items):
                return INVALID_PARAM1, f"item {index}: DO_JUMP target {target!r} is not an item"
            if int(target) == index:
                return INVALID_PARAM1, f"item {index}: DO_JUMP to itself"
    return ACCEPTED, ""
