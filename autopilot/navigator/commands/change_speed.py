"""DO_CHANGE_SPEED: the airspeed reference becomes param2 (m/s; -1 or NaN: unchanged)."""

from __future__ import annotations

import math

from autopilot.navigator.commands.base import ACCEPTED, DoCommand
from mavwire.dialect import mav


class ChangeSpeed(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_CHANGE_SPEED})

    def check(self, item):
        if not math.isfinite(item.param2) or (item.param2 != -1 and item.param2 < 0):
            return mav.MAV_MISSION_INVALID_PARAM2, f"item {item.seq}: speed {item.param2:g} invalid"
        return ACCEPTED, ""

    def run(self, run, seq, item, effects):
        if math.isfinite(item.param2) and item.param2 > 0:
            effects.speed_mps = item.param2
        return None
