"""Mission transfers over a bad radio: the default survey (107 items) uploaded and downloaded through
the lossy proxy (:mod:`gcs.radio`) against a real `cropwing autopilot` (no plant: the vehicle answers
mission transfers without one).

Per loss level (each way; plus duplicates and one-way jitter), N uploads and N downloads with
cropwing's client, then MAVSDK MissionRaw uploads if MAVSDK is installed. Prints success rate,
median and p99 wall time per level, and the ratio of each median to the 0 % level of the same run.

    .venv/bin/python benchmarks/radio_transfer.py --runs 20 --loss 0,10,30,50
"""

from __future__ import annotations

import argparse
import asyncio
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

from gcs.client import connect
from gcs.mission_source import load
from gcs.processes import Children, cropwing_argv
from gcs.radio import RadioProxy, RadioSettings


def _p99(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(0.99 * (len(ordered) - 1))))]


def _start_vehicle(children: Children, state: Path) -> tuple[int, int]:
    ap = children.start(
        "autopilot",
        cropwing_argv(
            "autopilot", "--gcs", "udpin:127.0.0.1:0", "--api", "udpin:127.0.0.1:0", "--state-dir", str(state)
        ),
        state.parent / "autopilot.log",
    )
    ready = ap.wait_for_line(r"ready .*links=(\S+)", 60).group(1)
    gcs_port, api_port = (int(p) for p in re.findall(r"udpin:[\d.]+:(\d+)", ready))
    return gcs_port, api_port


def _cropwing_runs(port: int, items: list, runs: int) -> dict[str, list]:
    """Times (s) of successful uploads and downloads, and failure counts."""
    out = {"upload": [], "download": [], "upload_fail": 0, "download_fail": 0}
    vehicle = connect(f"udpout:127.0.0.1:{port}", timeout=60)
    try:
        for _ in range(runs):
            t0 = time.monotonic()
            try:
                vehicle.upload_mission(items)
                out["upload"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001 - a benchmark counts every failure
                out["upload_fail"] += 1
                print(f"    upload failed: {exc}", file=sys.stderr)
            t0 = time.monotonic()
            try:
                back = vehicle.download_mission()
                if [(m.seq, m.command, m.x, m.y) for m in back] != [
                    (n, i.command, i.x, i.y) for n, i in enumerate(items)
                ]:
                    raise RuntimeError("downloaded items differ from the upload")
                out["download"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001
                out["download_fail"] += 1
                print(f"    download failed: {exc}", file=sys.stderr)
    finally:
        vehicle.close()
    return out


async def _mavsdk_runs_async(port: int, items: list, runs: int) -> tuple[list[float], int]:
    """MAVSDK 4 (native binding) MissionRaw uploads over ``port``: times (s) and failure count."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    from gcs.mavsdk_upload import raw_items

    raw = raw_items(items)
    times, failures = [], 0
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            return times, runs
        mission = MissionRawAsync(system)
        for _ in range(runs):
            t0 = time.monotonic()
            try:
                await mission.upload_mission(raw)
                times.append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001 - a benchmark counts every failure
                failures += 1
                print(f"    MAVSDK upload failed: {str(exc)[:120]}", file=sys.stderr)
    return times, failures


def _row(label: str, times: list[float], failures: int, base: float | None) -> str:
    total = len(times) + failures
    if not times:
        return f"  {label:<16} {len(times):>3}/{total:<3}  (no success)"
    median = statistics.median(times)
    ratio = f"x{median / base:5.2f}" if base else "    -"
    return (
        f"  {label:<16} {len(times):>3}/{total:<3} median {median:6.2f} s  p99 {_p99(times):6.2f} s  {ratio}"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=5, help="transfers per direction and loss level")
    p.add_argument("--loss", default="0,10,30,50", help="loss levels in percent, comma separated")
    p.add_argument("--dup", type=float, default=5.0, help="duplicate percent")
    p.add_argument("--jitter", default="50-300", help="one-way delay MIN-MAX ms")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--mavsdk", action="store_true", help="also MAVSDK MissionRaw uploads (api link)")
    p.add_argument(
        "--vehicle",
        metavar="GCS_PORT,API_PORT",
        help="use an autopilot already listening on these udpin ports of 127.0.0.1 instead of starting one",
    )
    args = p.parse_args(argv)
    levels = [float(x) for x in args.loss.split(",")]
    low, high = (float(x) / 1000.0 for x in args.jitter.split("-"))
    items = load(None, None).items
    print(f"radio_transfer: {len(items)}-item mission, {args.runs} runs per level, dup {args.dup:g} %, "
          f"jitter {args.jitter} ms, seed {args.seed}")  # fmt: skip
    base: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp, Children() as children:
        if args.vehicle:
            gcs_port, api_port = (int(x) for x in args.vehicle.split(","))
        else:
            gcs_port, api_port = _start_vehicle(children, Path(tmp) / "state")
        for n, loss in enumerate(levels):
            settings = RadioSettings(loss / 100.0, args.dup / 100.0, (low, high))
            print(f"loss {loss:g} %")
            with RadioProxy(("127.0.0.1", 0), ("127.0.0.1", gcs_port), settings, args.seed + n) as radio:
                res = _cropwing_runs(radio.address[1], items, args.runs)
            for kind in ("upload", "download"):
                times = res[kind]
                if loss == levels[0] and times:
                    base[kind] = statistics.median(times)
                print(_row(f"cropwing {kind}", times, res[kind + "_fail"], base.get(kind)))
            if args.mavsdk:
                with RadioProxy(("127.0.0.1", 0), ("127.0.0.1", api_port), settings, args.seed + n) as radio:
                    times, failures = asyncio.run(_mavsdk_runs_async(radio.address[1], items, args.runs))
                if loss == levels[0] and times:
                    base["mavsdk"] = statistics.median(times)
                print(_row("MAVSDK upload", times, failures, base.get("mavsdk")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
