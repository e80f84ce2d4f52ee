"""DO_JUMP: go back to item param1, param2 times (negative: for ever)."""

from __future__ import annotations

import math

from autopilot.navigator.commands.base import ACCEPTED, DoCommand
from mavwire.dialect import mav


class Jump(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_JUMP})

    def check_in_mission(self, index, items):
        target = items[index].param1
        if not math.isfinite(target) or target != int(target) or not 0 <= target < len(items):
            return mav.MAV_MISSION_INVALID_PARAM1, f"item {index}: DO_JUMP target {target!r} is not an item"
        if int(target) == index:
            return mav.MAV_MISSION_INVALID_PARAM1, f"item {index}: DO_JUMP to itself"
        return ACCEPTED, ""

    def run(self, run, seq, item, effects):
        done = run.jumps_done.get(seq, 0)
        repeat = int(item.param2) if math.isfinite(item.param2) else 0
        if repeat < 0 or done < repeat:
            run.jumps_done[seq] = done + 1
            return int(item.param1)
        return None
