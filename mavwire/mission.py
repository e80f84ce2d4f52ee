"""Mission items as MISSION_ITEM_INT carries them, and the command and frame groups both ends use.

Positions are MISSION_ITEM_INT's: ``x`` latitude and ``y`` longitude in degrees * 1e7 (int), ``z``
altitude in metres in the item's ``frame``. Command and frame numbers are pymavlink's enums; the
groups below are MAVLink's own classification (MAV_CMD numbers below 80 and 93-95 are NAV
commands; the ones listed with a position carry it in x/y/z), written once for the autopilot's
mission store and the ground side's planner, file formats and report.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from mavwire.dialect import mav

#: NAV commands whose x, y, z are a position (the aircraft flies to or around it)
POSITIONAL = frozenset(
    {
        mav.MAV_CMD_NAV_WAYPOINT,
        mav.MAV_CMD_NAV_LOITER_UNLIM,
        mav.MAV_CMD_NAV_LOITER_TURNS,
        mav.MAV_CMD_NAV_LOITER_TIME,
        mav.MAV_CMD_NAV_LAND,
        mav.MAV_CMD_NAV_TAKEOFF,
        mav.MAV_CMD_NAV_LOITER_TO_ALT,
        mav.MAV_CMD_NAV_SPLINE_WAYPOINT,
    }
)
_NAV_RANGE_END = 80
_NAV_OUTSIDE_RANGE = frozenset(
    {
        mav.MAV_CMD_NAV_VTOL_TAKEOFF,
        mav.MAV_CMD_NAV_VTOL_LAND,
        mav.MAV_CMD_NAV_DELAY,
        mav.MAV_CMD_NAV_PAYLOAD_PLACE,
        mav.MAV_CMD_NAV_LAST,
    }
)

#: MAV_FRAME values whose altitude is AMSL, above home, or above terrain (INT variants included)
FRAME_GLOBAL = frozenset({mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_INT})
FRAME_RELATIVE = frozenset({mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
FRAME_TERRAIN = frozenset({mav.MAV_FRAME_GLOBAL_TERRAIN_ALT, mav.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
POSITION_FRAMES = FRAME_GLOBAL | FRAME_RELATIVE | FRAME_TERRAIN


def is_nav(command: int) -> bool:
    """True for a NAV command (it is flown and must be reached), False for DO and CONDITION commands."""
    return command < _NAV_RANGE_END or command in _NAV_OUTSIDE_RANGE


def has_position(command: int, x: int, y: int) -> bool:
    """True when an item of ``command`` with these x, y names a place (0, 0 means 'here')."""
    return command in POSITIONAL and not (x == 0 and y == 0)


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MISSION_ITEM_INT's fields, as uploaded. Params in the units MAVLink defines for ``command``."""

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

    @property
    def has_position(self) -> bool:
        return has_position(self.command, self.x, self.y)

    def same_as(self, other: MissionItem) -> bool:
        """Equal field by field, NaN equal to NaN (a NaN yaw means 'unchanged' and must survive files)."""
        for name in self.__slots__:
            a, b = getattr(self, name), getattr(other, name)
            if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
                continue
            if a != b:
                return False
        return True

    def to_dict(self) -> dict:
        """JSON-ready fields (NaN params as None: JSON has no NaN)."""
        d = asdict(self)
        for key in ("param1", "param2", "param3", "param4", "z"):
            if math.isnan(d[key]):
                d[key] = None
        return d

    @classmethod
    def from_dict(cls, d: dict) -> MissionItem:
        nan = float("nan")
        params = (nan if d[k] is None else float(d[k]) for k in ("param1", "param2", "param3", "param4"))
        z = nan if d["z"] is None else float(d["z"])
        return cls(
            int(d["seq"]), int(d["frame"]), int(d["command"]), int(d["current"]), int(d["autocontinue"]),
            *params, int(d["x"]), int(d["y"]), z,
        )  # fmt: skip

    @classmethod
    def from_message(cls, msg) -> MissionItem:
        """From a received MISSION_ITEM_INT message."""
        return cls(
            msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
            msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z,
        )  # fmt: skip

    def to_message(self, target_system: int, target_component: int, mission_type: int = 0):
        """As a MISSION_ITEM_INT message to (target_system, target_component)."""
        return mav.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x, self.y,
            self.z, mission_type,
        )  # fmt: skip
