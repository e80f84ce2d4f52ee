"""The mission commands the navigator runs, one family per module, registered by name.

A new mission command is one new module (a :class:`~autopilot.navigator.commands.base.NavCommand`
or :class:`~autopilot.navigator.commands.base.DoCommand`) plus one ``register`` line below. NAV
commands not registered are refused at upload; DO commands not registered are accepted and run as
done at once.
"""

from __future__ import annotations

from autopilot.navigator.commands.base import MissionCommand
from autopilot.navigator.commands.cam_trigg_dist import CamTriggDist
from autopilot.navigator.commands.change_speed import ChangeSpeed
from autopilot.navigator.commands.delay import Delay
from autopilot.navigator.commands.jump import Jump
from autopilot.navigator.commands.land import Land
from autopilot.navigator.commands.loiter import Loiter
from autopilot.navigator.commands.rtl import ReturnToLaunch
from autopilot.navigator.commands.takeoff import Takeoff
from autopilot.navigator.commands.waypoint import Waypoint
from autopilot.registry import Registry

COMMANDS: Registry = Registry("mission command")
COMMANDS.register("waypoint", Waypoint())
COMMANDS.register("loiter", Loiter())
COMMANDS.register("delay", Delay())
COMMANDS.register("takeoff", Takeoff())
COMMANDS.register("rtl", ReturnToLaunch())
COMMANDS.register("land", Land())
COMMANDS.register("jump", Jump())
COMMANDS.register("change_speed", ChangeSpeed())
COMMANDS.register("cam_trigg_dist", CamTriggDist())


def handler_for(command: int) -> MissionCommand | None:
    """The registered handler of MAV_CMD ``command``, or None."""
    for name in COMMANDS:
        handler = COMMANDS[name]
        if command in handler.commands:
            return handler
    return None
