"""Builders of the mission items the survey planner emits (pure).

Items are :class:`mavwire.mission.MissionItem`, MISSION_ITEM_INT's own fields: ``x`` latitude and
``y`` longitude in degrees * 1e7 (int), ``z`` altitude in metres in the item's frame (the planner
uses MAV_FRAME_GLOBAL_RELATIVE_ALT: above home). Command and frame numbers are pymavlink's enums.
"""

from __future__ import annotations

import math
from dataclasses import replace

from mavwire.dialect import mav
from mavwire.mission import MissionItem

__all__ = [
    "MissionItem",
    "camera_trigger_distance",
    "change_speed",
    "deg_to_e7",
    "loiter_unlimited",
    "renumber",
    "return_to_launch",
    "takeoff",
    "waypoint",
]


def deg_to_e7(value_deg: float) -> int:
    return int(round(value_deg * 1e7))


def renumber(items: list[MissionItem]) -> list[MissionItem]:
    """Items with seq 0..n-1 in list order and exactly the first one current (MAVLink's rule).

    A DO_JUMP's target (param1) names an item by its seq before renumbering and is renumbered with
    it; a target no item had raises ValueError naming it.
    """
    new_seq = {item.seq: i for i, item in reversed(list(enumerate(items)))}
    out = []
    for i, item in enumerate(items):
        if item.command == mav.MAV_CMD_DO_JUMP:
            target = item.param1
            if not (math.isfinite(target) and target.is_integer() and int(target) in new_seq):
                raise ValueError(f"item {item.seq}: DO_JUMP target {target:g} is not an item of the mission")
            item = replace(item, param1=float(new_seq[int(target)]))
        out.append(replace(item, seq=i, current=1 if i == 0 else 0))
    return out


def jump_target_out(item: MissionItem, offset: int) -> MissionItem:
    """The item as a file numbers it, ``offset`` added to seq-valued params (a DO_JUMP's target)."""
    if item.command == mav.MAV_CMD_DO_JUMP:
        return replace(item, param1=item.param1 + offset)
    return item


def waypoint(lat_deg: float, lon_deg: float, alt_m: float, acceptance_m: float) -> MissionItem:
    """Pass-through NAV_WAYPOINT (hold 0, pass radius 0, yaw NaN = unchanged), altitude above home."""
    return MissionItem(
        0,
        mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mav.MAV_CMD_NAV_WAYPOINT,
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
        mav.MAV_FRAME_MISSION,
        mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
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
        mav.MAV_FRAME_MISSION,
        mav.MAV_CMD_DO_CHANGE_SPEED,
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
        mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mav.MAV_CMD_NAV_TAKEOFF,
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
        0, mav.MAV_FRAME_MISSION, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0
    )


def loiter_unlimited(lat_deg: float, lon_deg: float, alt_m: float, radius_m: float) -> MissionItem:
    """NAV_LOITER_UNLIM: circle clockwise (positive radius) at ``radius_m`` until told otherwise."""
    return MissionItem(
        0,
        mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mav.MAV_CMD_NAV_LOITER_UNLIM,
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
