"""MAVLink mission items as plain data, with exactly MISSION_ITEM_INT's fields.

Positions follow MISSION_ITEM_INT: ``x`` latitude and ``y`` longitude in degrees * 1e7 (int), ``z``
altitude in metres in the item's frame (frame 3: above home). Command and frame numbers are the
MAVLink common-dialect values, named here so the planner and the file formats share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_CAM_TRIGG_DIST = 206

#: commands whose x/y/z are a position (the rest carry zeros there)
POSITION_COMMANDS = frozenset({MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_TAKEOFF})


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One MISSION_ITEM_INT. Angles in degrees and distances in metres as MAVLink defines each param."""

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

    def same_as(self, other: MissionItem) -> bool:
        """Equal field by field, NaN equal to NaN (a NaN yaw means 'unchanged' and must survive files)."""
        for name in self.__slots__:
            a, b = getattr(self, name), getattr(other, name)
            if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
                continue
            if a != b:
                return False
        return True


def deg_to_e7(value_deg: float) -> int:
    return int(round(value_deg * 1e7))


def renumber(items: list[MissionItem]) -> list[MissionItem]:
    """Items with seq 0..n-1 in list order and exactly the first one current (MAVLink's rule)."""
    return [replace(item, seq=i, current=1 if i == 0 else 0) for i, item in enumerate(items)]


def waypoint(lat_deg: float, lon_deg: float, alt_m: float, acceptance_m: float) -> MissionItem:
    """Pass-through NAV_WAYPOINT (hold 0, pass radius 0, yaw NaN = unchanged), altitude above home."""
    return MissionItem(
        0,
        MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MAV_CMD_NAV_WAYPOINT,
        0,
        1,
        0.0,
        float(acceptance_m),
        0.0,
        math.nan,
        deg_to_e7(lat_deg),
        deg_to_e7(lon_deg),
        float(alt_m),
    )


def camera_trigger_distance(distance_m: float) -> MissionItem:
    """DO_SET_CAM_TRIGG_DIST: distance > 0 starts triggering, 0 stops; both shoot once now (param3 = 1).

    The start's shot is the lane's first image; the stop's is its last, taken where the aircraft
    passes the lane's end: the distance trigger alone, stepped at the board rate, fires the shot due
    there a fraction of a tick after the stop half of the time, and loses it.
    """
    return MissionItem(
        0,
        MAV_FRAME_MISSION,
        MAV_CMD_DO_SET_CAM_TRIGG_DIST,
        0,
        1,
        float(distance_m),
        0.0,
        1.0,
        0.0,
        0,
        0,
        0.0,
    )


def change_speed(speed_mps: float, speed_type: int) -> MissionItem:
    """DO_CHANGE_SPEED with throttle unchanged (-1); speed_type 0 airspeed, 1 ground speed."""
    return MissionItem(
        0,
        MAV_FRAME_MISSION,
        MAV_CMD_DO_CHANGE_SPEED,
        0,
        1,
        float(speed_type),
        float(speed_mps),
        -1.0,
        0.0,
        0,
        0,
        0.0,
    )


def takeoff(lat_deg: float, lon_deg: float, alt_m: float, pitch_deg: float) -> MissionItem:
    """NAV_TAKEOFF climbing at ``pitch_deg`` to ``alt_m`` above home."""
    return MissionItem(
        0,
        MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MAV_CMD_NAV_TAKEOFF,
        0,
        1,
        float(pitch_deg),
        0.0,
        0.0,
        math.nan,
        deg_to_e7(lat_deg),
        deg_to_e7(lon_deg),
        float(alt_m),
    )


def return_to_launch() -> MissionItem:
    return MissionItem(
        0, MAV_FRAME_MISSION, MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0
    )


def loiter_unlimited(lat_deg: float, lon_deg: float, alt_m: float, radius_m: float) -> MissionItem:
    """NAV_LOITER_UNLIM: circle clockwise (positive radius) at ``radius_m`` until told otherwise."""
    return MissionItem(
        0,
        MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MAV_CMD_NAV_LOITER_UNLIM,
        0,
        1,
        0.0,
        0.0,
        float(radius_m),
        math.nan,
        deg_to_e7(lat_deg),
        deg_to_e7(lon_deg),
        float(alt_m),
    )
