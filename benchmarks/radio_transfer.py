"""Mission transfers over a bad radio: the default survey (107 items) uploaded and downloaded through
the lossy proxy (:mod:`gcs.radio`) against a real `cropwing autopilot` (no plant: the vehicle answers
mission transfers without one), by cropwing's client and by MAVSDK-Python's MissionRaw.

Per loss level (each way; plus duplicates and one-way jitter) and client, N uploads each followed by
a download that must return the uploaded items. Prints per level and client: successes x/N, median
and p99 wall time up and down, and the ratio of each median to the 0 % level measured in the same
run (always measured first, with ``--baseline-runs`` runs when 0 is not among ``--loss``).

    .venv/bin/python benchmarks/radio_transfer.py --runs 20 --loss 10,30,50 --client cropwing,mavsdk
"""

from __future__ import annotations

import argparse
import asyncio
import re
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from gcs.client import connect
from gcs.mission_source import load
from gcs.processes import Children, cropwing_argv
from gcs.radio import RadioProxy, RadioSettings

CLIENTS = ("cropwing", "mavsdk")
#: a transfer taking longer than this counts as failed (s)
TRANSFER_LIMIT_S = 300.0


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


def _key(items) -> list[tuple]:
    return [(n, int(i.command), int(i.x), int(i.y)) for n, i in enumerate(items)]


def _result() -> dict:
    return {"upload": [], "download": [], "upload_fail": 0, "download_fail": 0}


def _cropwing_runs(port: int, items: list, runs: int) -> dict:
    """Times (s) of successful uploads and downloads, and failure counts."""
    out = _result()
    vehicle = connect(f"udpout:127.0.0.1:{port}", timeout=60)
    try:
        for _ in range(runs):
            t0 = time.monotonic()
            try:
                vehicle.upload_mission(items)
                out["upload"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001 - a benchmark counts every failure
                out["upload_fail"] += 1
                print(f"    cropwing upload failed: {exc}", file=sys.stderr)
            t0 = time.monotonic()
            try:
                back = vehicle.download_mission()
                if [(m.seq, m.command, m.x, m.y) for m in back] != _key(items):
                    raise RuntimeError("downloaded items differ from the upload")
                out["download"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001
                out["download_fail"] += 1
                print(f"    cropwing download failed: {exc}", file=sys.stderr)
    finally:
        vehicle.close()
    return out


async def _mavsdk_runs_async(port: int, items: list, runs: int, timeout_s: float | None) -> dict:
    """MAVSDK (native binding) MissionRaw uploads and downloads over ``port``."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    from gcs.mavsdk_upload import raw_items, set_transfer_timeout

    raw = raw_items(items)
    out = _result()
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        if timeout_s is not None:
            set_transfer_timeout(mavsdk, timeout_s)
        await mavsdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            return {**out, "upload_fail": runs, "download_fail": runs}
        mission = MissionRawAsync(system)
        for _ in range(runs):
            t0 = time.monotonic()
            try:
                await asyncio.wait_for(mission.upload_mission(raw), TRANSFER_LIMIT_S)
                out["upload"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001 - a benchmark counts every failure
                out["upload_fail"] += 1
                print(f"    MAVSDK upload failed: {str(exc)[:120]}", file=sys.stderr)
            t0 = time.monotonic()
            try:
                back = await asyncio.wait_for(mission.download_mission(), TRANSFER_LIMIT_S)
                if [(m.seq, m.command, m.x, m.y) for m in back] != _key(items):
                    raise RuntimeError("downloaded items differ from the upload")
                out["download"].append(time.monotonic() - t0)
            except Exception as exc:  # noqa: BLE001
                out["download_fail"] += 1
                print(f"    MAVSDK download failed: {str(exc)[:120]}", file=sys.stderr)
    return out


def _cell(times: list[float], failures: int, base: float | None) -> str:
    total = len(times) + failures
    if not times:
        return f"{0:>3}/{total:<3} {'-':>7} {'-':>7} {'-':>6}"
    median = statistics.median(times)
    ratio = f"x{median / base:.2f}" if base else "-"
    return f"{len(times):>3}/{total:<3} {median:7.2f} {_p99(times):7.2f} {ratio:>6}"


HEADER = (
    f"{'loss':>5} {'client':<9} | {'up ok':>7} {'median':>7} {'p99':>7} {'ratio':>6} "
    f"| {'down ok':>7} {'median':>7} {'p99':>7} {'ratio':>6}"
)


def _task(client: str, loss: float, runs: int, seed: int, args, items: list) -> dict:
    """``runs`` uploads+downloads by ``client`` through a fresh radio to a fresh vehicle (its own
    process, so no transfer of another task can make it refuse one of ours as busy). Runs in a
    worker process of its own: the radio's timing is not held up by the other tasks' threads."""
    low, high = (float(x) / 1000.0 for x in args.jitter.split("-"))
    settings = RadioSettings(loss / 100.0, args.dup / 100.0, (low, high))
    with tempfile.TemporaryDirectory() as tmp, Children() as children:
        gcs_port, api_port = _start_vehicle(children, Path(tmp) / "state")
        # the mission stored first over a clean link, so that every download has it to fetch even
        # when the upload through the radio before it failed
        with connect(f"udpout:127.0.0.1:{gcs_port}", timeout=60) as direct:
            direct.upload_mission(items)
        port = gcs_port if client == "cropwing" else api_port
        with RadioProxy(("127.0.0.1", 0), ("127.0.0.1", port), settings, seed) as radio:
            if client == "cropwing":
                return _cropwing_runs(radio.address[1], items, runs)
            return asyncio.run(_mavsdk_runs_async(radio.address[1], items, runs, args.mavsdk_timeout))


def _split(runs: int, workers: int) -> list[int]:
    workers = max(1, min(workers, runs))
    return [runs // workers + (1 if w < runs % workers else 0) for w in range(workers)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=5, help="uploads and downloads per loss level and client")
    p.add_argument("--baseline-runs", type=int, default=5, help="runs at 0 %% loss when 0 is not in --loss")
    p.add_argument("--loss", default="0,10,30,50", help="loss levels in percent, comma separated")
    p.add_argument("--client", default="cropwing,mavsdk", help="clients, comma separated: cropwing, mavsdk")
    p.add_argument("--dup", type=float, default=5.0, help="duplicate percent")
    p.add_argument("--jitter", default="50-300", help="one-way delay MIN-MAX ms")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--mavsdk-timeout",
        type=float,
        default=3.0,
        help="MAVSDK's transfer timeout (s) as a user sets it for a radio link; its default 0.5 s "
        "suits a local link and times out on answers still in flight over this one",
    )
    p.add_argument("--workers", type=int, default=5, help="vehicles sharing the runs of one level and client")
    p.add_argument("--jobs", type=int, default=16, help="transfers (vehicles) at once")
    args = p.parse_args(argv)
    asked = [float(x) for x in args.loss.split(",")]
    clients = [c.strip() for c in args.client.split(",") if c.strip()]
    if not clients or any(c not in CLIENTS for c in clients):
        p.error(f"--client: choose from {', '.join(CLIENTS)}")
    levels = asked if 0.0 in asked else [0.0, *asked]
    items = load(None, None).items
    print(
        f"radio_transfer: {len(items)}-item mission, {args.runs} runs per level and client"
        + ("" if 0.0 in asked else f" ({args.baseline_runs} at the 0 % baseline)")
        + f", dup {args.dup:g} %, jitter {args.jitter} ms each way, seed {args.seed}, "
        f"MAVSDK timeout {args.mavsdk_timeout:g} s, {args.workers} vehicles per cell",
        flush=True,
    )
    t_start = time.monotonic()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        cells = [(n, loss, c, client) for n, loss in enumerate(levels) for c, client in enumerate(clients)]
        futures = {(loss, client): [] for _, loss, _, client in cells}
        # the slowest first (MAVSDK asks one item at a time; more loss, more waits): the run ends sooner
        for n, loss, c, client in sorted(cells, key=lambda cell: (cell[3] != "mavsdk", -cell[1])):
            runs = args.runs if loss in asked else args.baseline_runs
            for w, share in enumerate(_split(runs, args.workers)):
                seed = args.seed + 1000 * n + 100 * c + w
                futures[(loss, client)].append(pool.submit(_task, client, loss, share, seed, args, items))
        results = {}
        for cell, futs in futures.items():
            merged = _result()
            for fut in futs:
                part = fut.result()
                for kind in ("upload", "download"):
                    merged[kind] += part[kind]
                    merged[kind + "_fail"] += part[kind + "_fail"]
            results[cell] = merged
            print(f"  done: {cell[0]:g} % {cell[1]} ({time.monotonic() - t_start:.0f} s)", flush=True)
    print()
    print(HEADER)
    for (loss, client), res in results.items():
        cells = []
        for kind in ("upload", "download"):
            base = results.get((0.0, client), {}).get(kind)
            base_median = statistics.median(base) if base else None
            cells.append(_cell(res[kind], res[kind + "_fail"], base_median))
        print(f"{loss:>4g}% {client:<9} | {cells[0]} | {cells[1]}")
    print(f"(wall time {time.monotonic() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
