"""`cropwing upload / download / arm / mode / params`: one-shot GCS commands on the scripting client.

Every command takes ``--connect URL`` (default ``udpin:0.0.0.0:14550``, where a vehicle pushes its GCS
link; MAVSDK-style ``udpin://`` URLs work too) and ``--timeout S``; ``--json`` prints one JSON object.
Exit status: 0 done, 2 bad input (bad URL, file, mode, value), 1 the vehicle refused or did not answer.
Other vehicle commands (`cropwing fence`, `takeoff`, `land`, `reboot`) build on :func:`vehicle_parser`,
:func:`emit` and :func:`run_command`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from gcs.client import BadUrl, CommandRejected, TransferFailed, UnknownMode, VehicleError, connect
from gcs.client.modes import check_mode_name
from gcs.client.urls import parse_url
from gcs.inputs import BadInput
from mavwire.dialect import mav
from mavwire.signing import read_key_file

DEFAULT_URL = "udpin:0.0.0.0:14550"
DEFAULT_MAVSDK_URL = "udpin://0.0.0.0:14540"


def common_options(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """``p`` with the options every vehicle command takes: --connect, --timeout (s), --json,
    --signing-key; returns ``p``."""
    p.add_argument("--connect", metavar="URL", help=f"vehicle link (default {DEFAULT_URL})")
    p.add_argument(
        "--timeout", type=float, default=30.0, metavar="S", help="seconds to wait for the vehicle (30)"
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign the link with this MAVLink 2 key (the autopilot's --signing-key file)",
    )
    return p


def vehicle_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """A parser for the vehicle command ``prog`` with :func:`common_options` already added."""
    return common_options(argparse.ArgumentParser(prog=prog, description=description))


def signing_key(path: str | None) -> bytes | None:
    """The secret of ``--signing-key`` (None without one); BadInput naming the file if unusable."""
    if path is None:
        return None
    try:
        return read_key_file(path)
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def emit(args, result: dict, human: str) -> None:
    """A command's result: ``result`` as one JSON line on stdout with --json, else ``human`` on
    stderr."""
    if args.json:
        print(json.dumps(result))
    else:
        print(human, file=sys.stderr)


def run_command(prog: str, args, body, check=lambda: None) -> int:
    """Run ``body(vehicle)`` on a connected vehicle, mapping errors to exit codes; ``check()`` runs
    first and raises BadInput / UnknownMode for bad input, so that is refused before any wait.

    ``args`` carries :func:`common_options`' options; every error is one line ``{prog}: ...`` on
    stderr. Returns ``body``'s status, 2 for bad input, 1 when the vehicle refused or did not answer."""
    url = args.connect or DEFAULT_URL
    try:
        check()
        parse_url(url)
        if not (math.isfinite(args.timeout) and args.timeout > 0):
            raise BadInput(f"--timeout {args.timeout!r} must be positive seconds")
        key = signing_key(args.signing_key)
    except (BadUrl, BadInput, UnknownMode) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    try:
        vehicle = connect(url, timeout=args.timeout, signing_key=key)
    except VehicleError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"{prog}: cannot open {url!r}: {exc}", file=sys.stderr)
        return 2
    try:
        return body(vehicle)
    except (UnknownMode, BadInput) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    except (CommandRejected, TransferFailed, VehicleError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 1
    finally:
        vehicle.close()


def _mission_items(path: str | None, scenario: str | None) -> list:
    """Items of a .plan / .waypoints, or of a freshly planned field (default: the paper's)."""
    from gcs import mission_source

    return mission_source.load(path, scenario).items


# ----------------------------------------------------------------------------------------- upload
def upload_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing upload",
        description="Upload a mission to a vehicle "
        "(a .plan/.waypoints, or a field planned now; default the paper's survey).",
    )
    p.add_argument("mission", nargs="?", metavar="PLAN|FIELD", help=".plan, .waypoints or a field file")
    p.add_argument("--scenario", metavar="FILE", help="scenario TOML when planning a field")
    p.add_argument(
        "--via",
        choices=("pymavlink", "mavsdk"),
        default="pymavlink",
        help="client library (default pymavlink; mavsdk uses MAVSDK-Python's MissionRaw)",
    )
    p.add_argument("--start", action="store_true", help="then arm and start the mission")
    p.add_argument("--wait", action="store_true", help="with --start: follow the mission to its end")
    p.add_argument(
        "--mission-timeout",
        type=float,
        default=900.0,
        metavar="S",
        help="with --wait: give up after S seconds (900)",
    )
    args = p.parse_args(argv)
    from gcs.planning.errors import PlanningError

    for name, value in (("PLAN|FIELD", args.mission), ("--scenario", args.scenario)):
        if value is not None and not Path(value).is_file():
            print(f"cropwing upload: {name} file {value!r} does not exist", file=sys.stderr)
            return 2
    if not (math.isfinite(args.mission_timeout) and args.mission_timeout > 0):
        print(
            f"cropwing upload: --mission-timeout {args.mission_timeout!r} must be positive", file=sys.stderr
        )
        return 2
    try:
        items = _mission_items(args.mission, args.scenario)
    except PlanningError as exc:
        print(f"cropwing upload: {exc}", file=sys.stderr)
        return 2
    if args.via == "mavsdk":
        return _upload_mavsdk(args, items)

    def body(vehicle) -> int:
        from gcs.planning.formats import for_autopilot

        vehicle.wait_ready(args.timeout)
        vehicle.upload_mission(for_autopilot(items, vehicle.home_lla, vehicle.autopilot))
        result = {"uploaded": len(items), "via": "pymavlink", "started": False, "finished": False}
        if args.start:
            vehicle.arm()
            vehicle.start_mission()
            result["started"] = True
            if args.wait:
                vehicle.wait_mission_complete(args.mission_timeout, _progress_printer(args.json))
                result["finished"] = True
        emit(
            args,
            result,
            f"uploaded {len(items)} items"
            + (", mission started" if args.start else "")
            + (" and finished" if result["finished"] else ""),
        )
        return 0

    return run_command("cropwing upload", args, body)


def _progress_printer(quiet: bool):
    def show(progress) -> None:
        if not quiet:
            print(f"\rmission item {progress.current}/{progress.total}", end="", file=sys.stderr, flush=True)

    return show


def _upload_mavsdk(args, items: list) -> int:
    from gcs import mavsdk_upload

    url = args.connect or DEFAULT_MAVSDK_URL
    try:
        parse_url(url)
        if args.signing_key:
            raise BadInput("--signing-key: MAVSDK-Python cannot sign a link; use --via pymavlink")
    except (BadUrl, BadInput) as exc:
        print(f"cropwing upload: {exc}", file=sys.stderr)
        return 2

    def show(current: int, total: int) -> None:
        if not args.json:
            print(f"\rmission item {current}/{total}", end="", file=sys.stderr, flush=True)

    try:
        result = mavsdk_upload.upload(
            url, items, args.start, args.start and args.wait, args.mission_timeout, show
        )
    except Exception as exc:  # MAVSDK raises its own error classes per plugin; all are failures here
        print(f"cropwing upload: MAVSDK: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    result["via"] = "mavsdk"
    if args.wait and not result["finished"]:
        print("cropwing upload: MAVSDK reports the mission as not finished", file=sys.stderr)
        return 1
    emit(
        args,
        result,
        f"uploaded {len(items)} items through MAVSDK" + (", mission started" if args.start else ""),
    )
    return 0


# --------------------------------------------------------------------------------------- download
def download_main(argv: list[str]) -> int:
    p = vehicle_parser(prog="cropwing download", description="Download the vehicle's mission.")
    p.add_argument("out", metavar="OUT", help="file to write: .plan or .waypoints")
    args = p.parse_args(argv)
    suffix = Path(args.out).suffix.lower()
    if suffix not in (".plan", ".waypoints"):
        print(f"cropwing download: OUT {args.out!r} must end in .plan or .waypoints", file=sys.stderr)
        return 2

    def body(vehicle) -> int:
        from gcs.planning import formats
        from mavwire.mission import MissionItem

        vehicle.wait_ready(args.timeout, need_gps=False)
        listed = [MissionItem.from_message(m) for m in vehicle.download_mission()]
        try:
            items = formats.mission_proper(listed, vehicle.autopilot)  # ArduPilot's seq 0 is home
        except ValueError as exc:
            raise VehicleError(f"the vehicle's mission: {exc}") from None
        h = vehicle.home
        home = (h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)
        if suffix == ".plan":
            text = json.dumps(formats.plan_document(items, home, _cruise_speed(items)), indent=1) + "\n"
        else:
            text = formats.waypoints_text(items, home)
        formats.write_files({Path(args.out): text})
        emit(args, {"downloaded": len(items), "out": args.out}, f"wrote {len(items)} items to {args.out}")
        return 0

    return run_command("cropwing download", args, body)


def _cruise_speed(items: list) -> float:
    speeds = [it.param2 for it in items if it.command == mav.MAV_CMD_DO_CHANGE_SPEED and it.param2 > 0]
    return speeds[0] if speeds else 0.0


# -------------------------------------------------------------------------------------- arm, mode
def arm_main(argv: list[str]) -> int:
    p = vehicle_parser(prog="cropwing arm", description="Arm (or --disarm) a vehicle.")
    p.add_argument("--disarm", action="store_true", help="disarm instead")
    p.add_argument(
        "--force",
        action="store_true",
        help="skip the vehicle's pre-arm checks; with --disarm, disarm even in flight (21196)",
    )
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        (vehicle.disarm if args.disarm else vehicle.arm)(force=args.force)
        state = "disarmed" if args.disarm else "armed"
        emit(args, {"state": state}, f"vehicle {state}")
        return 0

    return run_command("cropwing arm", args, body)


def mode_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing mode",
        description="Set a vehicle's flight mode "
        "(ArduPlane names: AUTO, RTL, LOITER, GUIDED, MANUAL, FBWA, TAKEOFF...).",
    )
    p.add_argument("name", metavar="MODE")
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        if args.name.upper() == "RTL":
            vehicle.return_to_launch()
        else:
            vehicle.set_mode(args.name)
        emit(args, {"mode": args.name.upper()}, f"mode {args.name.upper()} accepted")
        return 0

    return run_command("cropwing mode", args, body, lambda: check_mode_name(args.name))


def photo_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing photo",
        description="Take one photo with the vehicle's camera (IMAGE_START_CAPTURE).",
    )
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        vehicle.command(mav.MAV_CMD_IMAGE_START_CAPTURE, [0, 0, 1])
        emit(args, {"photo": True}, "photo requested")
        return 0

    return run_command("cropwing photo", args, body)


def pause_main(argv: list[str]) -> int:
    p = vehicle_parser(
        prog="cropwing pause",
        description="Hold the mission, circling where the aircraft is (DO_PAUSE_CONTINUE); "
        "--continue resumes it.",
    )
    p.add_argument("--continue", dest="resume", action="store_true", help="resume the paused mission")
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        vehicle.command(mav.MAV_CMD_DO_PAUSE_CONTINUE, [1 if args.resume else 0])
        state = "continued" if args.resume else "paused"
        emit(args, {"mission": state}, f"mission {state}")
        return 0

    return run_command("cropwing pause", args, body)


# ----------------------------------------------------------------------------------------- params
def params_main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="cropwing params", description="List, get or set a vehicle's parameters."
    )
    sub = p.add_subparsers(dest="action", required=True)
    common_options(sub.add_parser("list", help="all parameters"))
    common_options(sub.add_parser("get", help="one parameter")).add_argument("name")
    setp = common_options(sub.add_parser("set", help="set one parameter"))
    setp.add_argument("name")
    setp.add_argument("value")
    args = p.parse_args(argv)

    def body(vehicle) -> int:
        if args.action == "list":
            values = vehicle.list_params(timeout=max(args.timeout, 10.0))
            if args.json:
                print(json.dumps(values))
            else:
                for name, value in values.items():
                    print(f"{name:<16} {value}")
            return 0
        if args.action == "get":
            value = vehicle.get_param(args.name)
            print(json.dumps({args.name: value}) if args.json else f"{args.name} {value}")
            return 0
        echoed = vehicle.set_param(args.name, _param_value(args.value))
        emit(args, {args.name: echoed}, f"{args.name} = {echoed}")
        return 0

    return run_command(
        "cropwing params", args, body, lambda: args.action == "set" and _param_value(args.value)
    )


def _param_value(text: str) -> int | float:
    """A parameter value typed on the command line; BadInput unless it is a finite number."""
    try:
        number = float(text)
    except ValueError:
        raise BadInput(f"parameter value {text!r} is not a number") from None
    if not math.isfinite(number):
        raise BadInput(f"parameter value {text!r} is not finite")
    return int(number) if number.is_integer() else number
