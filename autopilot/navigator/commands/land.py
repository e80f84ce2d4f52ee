"""NAV_LAND: flown as a waypoint whose reaching completes the mission (there is no landing here)."""

from __future__ import annotations

from autopilot.navigator.commands.base import MissionCommand
from autopilot.navigator.commands.waypoint import Waypoint
from mavwire.dialect import mav


class Land(Waypoint):
    commands = frozenset({mav.MAV_CMD_NAV_LAND})
    here_allowed = True
    ends_mission = True

    def check(self, item):
        return MissionCommand.check(self, item)  # no acceptance radius in param2
