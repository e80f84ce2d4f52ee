"""`cropwing reboot`: MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN (param1 1) to a vehicle, and the wait until it
is back.

The vehicle refuses while armed unless ``--force`` (param6 20190226, ArduPilot's magic); accepted, it
acks first, then restarts with its parameters, mission, fence and rally points, and says
"Initialising" when its new core is up, which this command waits for (``--timeout`` s).
"""

from __future__ import annotations

import queue
import time

from gcs.client import VehicleError
from gcs.commands import emit, run_command, vehicle_parser
from mavwire.dialect import mav

REBOOT_FORCE_MAGIC = 20190226  # param6: reboot even while armed (ArduPilot's handle_preflight_reboot)
BACK_TEXT = "Initialising"  # the restarted vehicle's first status text


def _came_back(texts: queue.Queue, deadline: float) -> bool:
    """True when the next status text before ``deadline`` (monotonic s) is the vehicle's boot text."""
    try:
        return texts.get(timeout=max(0.0, deadline - time.monotonic())).startswith(BACK_TEXT)
    except queue.Empty:
        return False


def main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing reboot",
        description="Reboot the autopilot (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN) and wait until it is "
        "back; refused while armed unless --force.",
    )
    p.add_argument("--force", action="store_true", help="reboot even while armed (param6 20190226)")
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        texts: queue.Queue = queue.Queue()
        remove = vehicle.subscribe("STATUSTEXT", lambda m: texts.put(m.text))
        try:
            force = REBOOT_FORCE_MAGIC if args.force else 0
            vehicle.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, [1, 0, 0, 0, 0, force, 0])
            deadline = time.monotonic() + args.timeout
            while not _came_back(texts, deadline):
                if time.monotonic() >= deadline:
                    raise VehicleError(f"reboot accepted, but the vehicle was not back in {args.timeout:g} s")
        finally:
            remove()
        emit(args, {"rebooted": True}, "vehicle rebooted")
        return 0

    return run_command("cropwing reboot", args, body)
