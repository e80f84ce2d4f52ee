"""SITL speed: the real-time factor of the whole SITL on the default survey, and its cost per tick.

Runs `cropwing sim --speed max` and `cropwing autopilot` as processes on free loopback ports
(:mod:`gcs.processes`), uploads the planner's default survey with the scripting client, arms, flies it
to the end in lockstep and prints:

- the real-time factor (simulated seconds per wall second, from arming to mission complete);
- the autopilot's wall time per board tick split into link (plant-link parse + answer), navigation/
  guidance and control, as median and p99 (from the autopilot's timing line on exit);
- the ratio against a baseline measured in the same run: the same survey flown in one process
  (:func:`gcs.sil.run_sil`: the plant and the autopilot's core, HIL frames passed in memory, no
  sockets and no other processes), which bounds what the processes and sockets cost.

Usage: python benchmarks/sitl_speed.py [--controller NAME] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from autopilot.control.registry import CONTROLLERS
from gcs.client import Vehicle
from gcs.processes import Children, cropwing_argv

BOARD_PERIOD_S = 0.05
SITL_TIMEOUT_S = 600.0


def fly_sitl(controller: str, items, folder: Path) -> dict:
    """The survey over MAVLink with real processes; logs and autopilot state in ``folder``."""
    vehicle = Vehicle("udpin:127.0.0.1:0")
    try:
        with Children() as children:
            sim = children.start(
                "sim",
                cropwing_argv(
                    "sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max",
                    "--disturbance", "paper", "--spread", "0.1", "--seed", "1",
                ),
                folder / "sim.log",
            )  # fmt: skip
            port = int(sim.wait_for_line(r"listening on tcp:[\d.]+:(\d+)", 60).group(1))
            ap = children.start(
                "autopilot",
                cropwing_argv(
                    "autopilot", "--sim", f"tcp:127.0.0.1:{port}",
                    "--gcs", f"udpout:127.0.0.1:{vehicle.local_port}", "--api", "none",
                    "--controller", controller, "--state-dir", str(folder / "state"),
                ),
                folder / "autopilot.log",
            )  # fmt: skip
            vehicle.wait_ready(timeout=60)
            vehicle.upload_mission(items)
            vehicle.set_mode("AUTO")
            vehicle.arm()
            armed_at = time.monotonic()
            start_ms = None
            while not vehicle.progress.finished:
                if time.monotonic() - armed_at > SITL_TIMEOUT_S:
                    raise RuntimeError("the mission did not complete")
                children.check_alive()
                pos = vehicle.latest.get("GLOBAL_POSITION_INT")
                if pos is not None and start_ms is None:
                    start_ms = pos.time_boot_ms
                time.sleep(0.05)
            wall = time.monotonic() - armed_at
            end_ms = vehicle.latest["GLOBAL_POSITION_INT"].time_boot_ms
            ap.stop()  # the autopilot prints its timing line on exit
            log = ap.stderr_text()
    finally:
        vehicle.close()
    timing = {k: float(v) for k, v in re.findall(r"(\w+_us_\w+)=([\d.]+)", log)}
    ticks = re.search(r"timing ticks=(\d+)", log)
    sim_s = int(ticks.group(1)) * BOARD_PERIOD_S if ticks else (end_ms - (start_ms or 0)) * 1e-3
    return {"sim_s": sim_s, "wall_s": wall, "rtf": sim_s / wall, **timing}


def fly_in_process(controller: str, items) -> dict:
    """The baseline: the same survey with the plant and the autopilot's core in one process."""
    from gcs.sil import run_sil

    stamps: list[float] = []
    t0 = time.perf_counter()
    result = run_sil(
        items, controller=controller, max_sim_s=3600.0, on_tick=lambda _t: stamps.append(time.perf_counter())
    )
    wall = time.perf_counter() - t0
    per_tick = np.diff(stamps)
    sim_s = result.t_usec[-1] * 1e-6
    return {
        "sim_s": sim_s,
        "wall_s": wall,
        "rtf": sim_s / wall,
        "tick_us_median": float(np.median(per_tick) * 1e6),
        "tick_us_p99": float(np.percentile(per_tick, 99) * 1e6),
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", default="trmpc", choices=CONTROLLERS.names)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args()
    import gcs.planning as planning

    items = planning.plan_survey(planning.default_scenario()).items
    with tempfile.TemporaryDirectory() as folder:
        sitl = fly_sitl(args.controller, items, Path(folder))
    base = fly_in_process(args.controller, items)
    out = {
        "controller": args.controller,
        "sitl": sitl,
        "in_process_baseline": base,
        "rtf_ratio_sitl_over_baseline": sitl["rtf"] / base["rtf"] if base["rtf"] > 0 else math.nan,
        "target_rtf": 100.0,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"SITL ({args.controller}): {sitl['sim_s']:.1f} s simulated in {sitl['wall_s']:.2f} s wall = "
        f"{sitl['rtf']:.1f}x real time (target >= 100x)"
    )
    for name in ("link", "guidance", "control"):
        print(
            f"  per board tick, {name:<9}: median {sitl.get(name + '_us_median', math.nan):8.1f} us, "
            f"p99 {sitl.get(name + '_us_p99', math.nan):8.1f} us"
        )
    print(
        f"baseline, one process, no sockets: {base['rtf']:.1f}x real time; per tick median "
        f"{base['tick_us_median']:.1f} us, p99 {base['tick_us_p99']:.1f} us"
    )
    print(f"ratio SITL / baseline real-time factor: {out['rtf_ratio_sitl_over_baseline']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
