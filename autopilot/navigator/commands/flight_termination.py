"""DO_FLIGHTTERMINATION: param1 > 0.5 ends the flight (autopilot/termination.py); else nothing."""

from __future__ import annotations

import math

from autopilot.navigator.commands.base import ACCEPTED, DoCommand
from mavwire.dialect import mav


class FlightTermination(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_FLIGHTTERMINATION})

    def check(self, item):
        if not math.isfinite(item.param1):
            return mav.MAV_MISSION_INVALID_PARAM1, f"item {item.seq}: termination flag {item.param1!r}"
        return ACCEPTED, ""

    def run(self, run, seq, item, effects):
        if item.param1 > 0.5:
            effects.terminate = True
        return None
