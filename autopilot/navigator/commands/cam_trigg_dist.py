"""DO_SET_CAM_TRIGG_DIST: camera shots every param1 metres (0 stops), one at once if param3 is 1."""

from __future__ import annotations

import math

from autopilot.navigator.commands.base import ACCEPTED, DoCommand
from mavwire.dialect import mav


class CamTriggDist(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST})

    def check(self, item):
        if not (math.isfinite(item.param1) and item.param1 >= 0):
            return (
                mav.MAV_MISSION_INVALID_PARAM1,
                f"item {item.seq}: trigger distance {item.param1!r} invalid",
            )
        return ACCEPTED, ""

    def run(self, run, seq, item, effects):
        effects.camera_distance_m = item.param1
        if math.isfinite(item.param3) and item.param3 == 1:
            effects.trigger_now = True
        return None
