"""DO_DIGICAM_CONTROL: one camera shot when the shoot field (param5, MISSION_ITEM_INT's x) is 1.

Session, zoom and focus (param1-4) have nothing to drive on this camera and are ignored.
"""

from __future__ import annotations

from autopilot.navigator.commands.base import DoCommand
from mavwire.dialect import mav


class DigicamControl(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_DIGICAM_CONTROL})

    def run(self, run, seq, item, effects):
        if item.x == 1:
            effects.trigger_now = True
        return None
