"""`cropwing takeoff` and `cropwing land`: MAV_CMD_NAV_TAKEOFF and MAV_CMD_NAV_LAND to a vehicle.

``takeoff [--alt M]`` switches the vehicle to TAKEOFF (on the ground, armed, it launches; in the air
it climbs) up to ``--alt`` m above home (its TKOFF_ALT when not given); ``land`` flies the mission's
landing sequence from its nearest DO_LAND_START, or lands straight ahead.
"""

from __future__ import annotations

import math

from gcs.commands import emit, run_command, vehicle_parser
from gcs.inputs import BadInput
from mavwire.dialect import mav


def takeoff_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing takeoff",
        description="Take off (MAV_CMD_NAV_TAKEOFF): TAKEOFF mode up to --alt m above home; "
        "on the ground and armed, the launch.",
    )
    p.add_argument(
        "--alt", type=float, help="altitude above home to climb to (m; default the vehicle's TKOFF_ALT)"
    )
    args = p.parse_args(argv)

    def check() -> None:
        if args.alt is not None and not (math.isfinite(args.alt) and args.alt > 0):
            raise BadInput(f"--alt {args.alt!r} must be a positive altitude in metres")

    def body(vehicle) -> int:
        vehicle.command(mav.MAV_CMD_NAV_TAKEOFF, [0, 0, 0, 0, 0, 0, args.alt or 0.0])
        emit(args, {"takeoff": True, "alt_m": args.alt}, "take-off started")
        return 0

    return run_command("cropwing takeoff", args, body, check)


def land_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing land",
        description="Land (MAV_CMD_NAV_LAND): the mission's landing sequence from its nearest "
        "DO_LAND_START, else straight ahead.",
    )
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        vehicle.command(mav.MAV_CMD_NAV_LAND)
        emit(args, {"land": True}, "landing started")
        return 0

    return run_command("cropwing land", args, body)
