"""`cropwing fence upload|download|clear`: a vehicle's geofence (or, with --rally, its rally points).

``upload FILE`` reads a MAVProxy fence file (point list or QGC WPL 110; rally: RALLY lines or QGC
WPL 110, :mod:`gcs.fence_files`) and uploads it as mission type FENCE (RALLY); ``--enable`` then
sends DO_FENCE_ENABLE. ``download [OUT]`` writes the vehicle's items as QGC WPL 110 (stdout without
OUT). ``clear`` removes them. Same options and exit statuses as `cropwing upload`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs.commands import common_options, emit, run_command
from gcs.fence_files import FenceFileError, read_fence, read_rally, write_wpl
from gcs.inputs import BadInput
from mavwire.dialect import mav
from mavwire.mission import MissionItem


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cropwing fence",
        description="Upload, download or clear a vehicle's geofence (--rally: its rally points).",
    )
    sub = p.add_subparsers(dest="action", required=True)
    up = common_options(sub.add_parser("upload", help="upload a fence (or rally) file"))
    up.add_argument("file", metavar="FILE", help="MAVProxy fence/rally file or QGC WPL 110")
    up.add_argument("--enable", action="store_true", help="then enable the fence (DO_FENCE_ENABLE)")
    down = common_options(sub.add_parser("download", help="write the vehicle's fence (or rally) items"))
    down.add_argument("out", nargs="?", metavar="OUT", help="QGC WPL 110 file to write (default stdout)")
    common_options(sub.add_parser("clear", help="remove the vehicle's fence (or rally points)"))
    for parser in sub.choices.values():
        parser.add_argument("--rally", action="store_true", help="the rally points instead of the fence")
    return p


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    mission_type = mav.MAV_MISSION_TYPE_RALLY if args.rally else mav.MAV_MISSION_TYPE_FENCE
    kind = "rally points" if args.rally else "fence items"
    items: list[MissionItem] = []

    def check() -> None:
        """Read the file to upload (into ``items``); BadInput naming it if it cannot be read or used."""
        if args.action != "upload":
            return
        try:
            items[:] = (read_rally if args.rally else read_fence)(Path(args.file).read_text())
        except OSError as exc:
            raise BadInput(f"cannot read {args.file!r}: {exc}") from None
        except UnicodeDecodeError:
            raise BadInput(f"{args.file}: not a text file (not UTF-8)") from None
        except FenceFileError as exc:
            raise BadInput(f"{args.file}: {exc}") from None
        if args.enable and args.rally:
            raise BadInput("--enable is for a fence, not rally points")

    def body(vehicle) -> int:
        if args.action == "upload":
            vehicle.upload_mission(items, mission_type=mission_type)
            if args.enable:
                vehicle.command(mav.MAV_CMD_DO_FENCE_ENABLE, [1])
            text = f"uploaded {len(items)} {kind}" + (", fence enabled" if args.enable else "")
            emit(args, {"uploaded": len(items), "mission_type": mission_type, "enabled": args.enable}, text)
        elif args.action == "download":
            got = [MissionItem.from_message(m) for m in vehicle.download_mission(mission_type=mission_type)]
            text = write_wpl(got)
            result = {"downloaded": len(got), "out": args.out}
            if args.out is not None:
                Path(args.out).write_text(text)
            elif args.json:
                result["wpl"] = text  # stdout carries the one JSON object
            else:
                print(text, end="")
            emit(args, result, f"downloaded {len(got)} {kind}")
        else:
            vehicle.clear_mission(mission_type=mission_type)
            emit(args, {"cleared": True, "mission_type": mission_type}, f"cleared the {kind}")
        return 0

    return run_command("cropwing fence", args, body, check)
