"""NAV_RETURN_TO_LAUNCH: the mission ends here and the vehicle switches to RTL."""

from __future__ import annotations

from autopilot.navigator.commands.base import NavCommand, Verdict
from mavwire.dialect import mav


class ReturnToLaunch(NavCommand):
    commands = frozenset({mav.MAV_CMD_NAV_RETURN_TO_LAUNCH})

    def verify(self, run, nav, state, step):
        return Verdict(None, True, None, "rtl")
