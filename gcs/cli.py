"""The `cropwing` console script: one entry point, one subcommand per tool.

Each subcommand lives in the package that owns it (`sim`, `autopilot`, `gcs`) and exposes
``main(argv: list[str]) -> int``. This launcher only looks the subcommand up and imports its module
when it is asked for, so `cropwing sim` never loads the ground side and the packages stay independent:
at run time they still talk to each other only through MAVLink and files.

Exit status everywhere: 0 success, 2 bad input (one-line reason naming the value), 1 failure.
"""

from __future__ import annotations

import importlib
import sys

#: subcommand -> (module, function, one-line summary)
SUBCOMMANDS: dict[str, tuple[str, str, str]] = {
    "sim": ("sim.cli", "main", "run the 6-DOF plant as a MAVLink HIL server; `sim trim`, `sim linearize`"),
    "autopilot": ("autopilot.cli", "main", "run the autopilot process (MAVLink vehicle, TRMPC/PID/LQR)"),
    "design": ("autopilot.control.design_cli", "main", "TRMPC design: K, tube, tightening, terminal set"),
    "plan": ("gcs.planning.cli", "main", "plan a snake survey mission from a field polygon and camera/GSD"),
    "fly": ("gcs.fly", "main", "plan, start sim + autopilot, upload, fly in lockstep, report (the main job)"),
    "upload": ("gcs.commands", "upload_main", "upload a mission (.plan/.waypoints) to a vehicle"),
    "download": ("gcs.commands", "download_main", "download the vehicle's mission to a file"),
    "arm": ("gcs.commands", "arm_main", "arm or disarm a vehicle"),
    "mode": ("gcs.commands", "mode_main", "set a vehicle's flight mode"),
    "pause": ("gcs.commands", "pause_main", "pause a vehicle's mission (--continue resumes it)"),
    "fence": ("gcs.fence", "main", "upload, download or clear a vehicle's geofence (--rally: rally points)"),
    "photo": ("gcs.commands", "photo_main", "take one photo with a vehicle's camera"),
    "takeoff": ("gcs.takeoff_land", "takeoff_main", "take off (TAKEOFF mode; on the ground, the launch)"),
    "land": ("gcs.takeoff_land", "land_main", "land: the mission's DO_LAND_START sequence or straight ahead"),
    "params": ("gcs.commands", "params_main", "list, get or set a vehicle's parameters"),
    "reboot": ("gcs.reboot", "main", "reboot a vehicle's autopilot (state kept) and wait until it is back"),
    "monitor": ("gcs.monitor", "main", "live view of position, mode, mission progress and cross-track error"),
    "replay": ("gcs.replay", "main", "metrics and plots from a .tlog"),
    "photos": ("gcs.photos", "main", "photo geotags (csv, ODM geo.txt, GeoJSON, KML) from a .tlog"),
    "compare": ("gcs.compare", "main", "fly the same mission SIL and HIL and compare the trajectories"),
    "campaign": ("gcs.campaign", "main", "Monte Carlo campaign of flights"),
    "radio": ("gcs.radio", "main", "a lossy radio: UDP proxy dropping, duplicating and delaying datagrams"),
    "season": ("gcs.season", "main", "a season of flights over fields and dates from a TOML list, one table"),
}


def _usage() -> str:
    width = max(len(name) for name in SUBCOMMANDS)
    lines = [
        "usage: cropwing SUBCOMMAND [options]   (cropwing SUBCOMMAND --help for its options)",
        "",
        "subcommands:",
    ]
    lines += [f"  {name:<{width}}  {summary}" for name, (_, _, summary) in SUBCOMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    name, rest = args[0], args[1:]
    if name not in SUBCOMMANDS:
        print(f"cropwing: unknown subcommand {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module_name, function_name, _ = SUBCOMMANDS[name]
    module = importlib.import_module(module_name)
    return int(getattr(module, function_name)(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
