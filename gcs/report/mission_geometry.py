"""The flown mission's legs and lanes from its MAVLink items (pure).

A leg joins two consecutive items that name a place (:data:`mavwire.mission.POSITIONAL` commands with
a position). A lane is a leg flown with the camera triggering: the last DO_SET_CAM_TRIGG_DIST before
the leg's end item has a distance > 0, as the survey planner emits them (trigger distance d after
each lane start, 0 after its end).
A leg is active while MISSION_CURRENT points at its end item or at a DO item before it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.report.geometry import to_en
from mavwire.dialect import mav
from mavwire.mission import FRAME_GLOBAL, MissionItem


@dataclass(frozen=True)
class Leg:
    """From item ``start_seq`` to item ``end_seq``; a, b in local east/north metres; alt above home."""

    start_seq: int
    end_seq: int
    a: tuple[float, float]
    b: tuple[float, float]
    alt_m: float
    is_lane: bool
    airspeed_mps: float | None
    trigger_distance_m: float

    @property
    def length(self) -> float:
        return float(np.hypot(self.b[0] - self.a[0], self.b[1] - self.a[1]))


def item_altitude(item: MissionItem, home_alt_amsl: float) -> float:
    """Item altitude above home (m) from its frame (absolute frames are converted)."""
    if item.frame in FRAME_GLOBAL:
        return item.z - home_alt_amsl
    return item.z


def legs(
    items: list[MissionItem], home: tuple[float, float, float], skip_home_item: bool = False
) -> list[Leg]:
    """The mission's legs in flight order (``skip_home_item``: seq 0 is ArduPilot's home slot). A
    seq 0 that is a home line (a NAV_WAYPOINT in an AMSL frame, which ArduPilot ground stations and
    cropwing's own uploads to ArduPilot put there) is never a leg's start either: it is not flown."""
    out: list[Leg] = []
    previous = None
    trigger = 0.0
    speed: float | None = None
    for item in items:
        if item.seq == 0 and (skip_home_item or is_home_line(item)):
            continue
        if item.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
            trigger = max(item.param1, 0.0)
            continue
        if item.command == mav.MAV_CMD_DO_CHANGE_SPEED and item.param2 > 0 and int(item.param1) == 0:
            speed = item.param2
            continue
        if not item.has_position:
            continue
        e, n = to_en(item.x * 1e-7, item.y * 1e-7, home)
        point = (float(e), float(n))
        if previous is not None:
            lane = trigger > 0
            out.append(
                Leg(
                    previous[0],
                    item.seq,
                    previous[1],
                    point,
                    item_altitude(item, home[2]),
                    lane,
                    speed,
                    trigger if lane else 0.0,
                )
            )
        previous = (item.seq, point)
    return out


def is_home_line(item: MissionItem) -> bool:
    """True for the home line at seq 0: a NAV_WAYPOINT with an AMSL altitude."""
    return item.seq == 0 and item.command == mav.MAV_CMD_NAV_WAYPOINT and item.frame in FRAME_GLOBAL


def active_leg_index(legs_: list[Leg], seq: np.ndarray) -> np.ndarray:
    """Index into ``legs_`` of the leg being flown for each MISSION_CURRENT ``seq`` (-1 for none)."""
    out = np.full(np.shape(seq), -1, dtype=int)
    for i, leg in enumerate(legs_):
        out[(seq > leg.start_seq) & (seq <= leg.end_seq)] = i
    return out
