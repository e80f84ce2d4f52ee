"""DO_SET_SERVO: auxiliary servo param1 to param2 us (autopilot/outputs.py: flight outputs refused)."""

from __future__ import annotations

from autopilot.navigator.commands.base import ACCEPTED, DoCommand
from autopilot.outputs import servo_problem
from mavwire.dialect import mav


class SetServo(DoCommand):
    commands = frozenset({mav.MAV_CMD_DO_SET_SERVO})

    def check(self, item):
        problem = servo_problem(item.param1, item.param2)
        if problem:
            bad = "INVALID_PARAM1" if problem.startswith("servo") else "INVALID_PARAM2"
            return getattr(mav, f"MAV_MISSION_{bad}"), f"item {item.seq}: DO_SET_SERVO {problem}"
        return ACCEPTED, ""

    def run(self, run, seq, item, effects):
        effects.servos.append((int(item.param1), int(item.param2)))
        return None
