"""DO_LAND_START: a marker where a landing sequence begins; running it does nothing.

MAV_CMD_DO_LAND_START sent as a command jumps the mission to the nearest marker
(autopilot/navigator/requests.py); what follows the marker is flown as any mission.
"""

from __future__ import annotations

from autopilot.navigator.commands.base import DoCommand
from mavwire.dialect import mav


class LandStart(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_LAND_START})

    def run(self, run, seq, item, effects):
        return None
