"""The mission commands the navigator runs, one family per module, registered by name.

A new mission command is one new module (a :class:`~autopilot.navigator.commands.base.NavCommand`
or :class:`~autopilot.navigator.commands.base.DoCommand`) plus one ``register`` line below. A
command not registered is refused at upload (autopilot/mission/checks.py).
"""

from __future__ import annotations

from autopilot.navigator.commands.base import MissionCommand
from autopilot.navigator.commands.cam_trigg_dist import CamTriggDist
from autopilot.navigator.commands.change_speed import ChangeSpeed
from autopilot.navigator.commands.delay import Delay
from autopilot.navigator.commands.digicam import DigicamControl
from autopilot.navigator.commands.flight_termination import FlightTermination
from autopilot.navigator.commands.jump import Jump
from autopilot.navigator.commands.land import Land
from autopilot.navigator.commands.land_start import LandStart
from autopilot.navigator.commands.loiter import Loiter
from autopilot.navigator.commands.rtl import ReturnToLaunch
from autopilot.navigator.commands.set_servo import SetServo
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
COMMANDS.register("land_start", LandStart())
COMMANDS.register("set_servo", SetServo())
COMMANDS.register("digicam_control", DigicamControl())
COMMANDS.register("flight_termination", FlightTermination())


def handler_for(command: int) -> MissionCommand | None:
    """The registered handler of MAV_CMD ``command``, or None."""
    for name in COMMANDS:
        handler = COMMANDS[name]
        if command in handler.commands:
            return handler
    return None
