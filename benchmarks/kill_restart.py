"""kill -9 of `cropwing autopilot` at random (seeded) moments of a mission, N times, each followed by a
restart on the same state folder against the same `cropwing sim` (tests/autopilot/kill_restart.py).

Prints how often the state files read back, home and the current item were kept and the vehicle came
back armed in the mode RESTART_MODE names (a random one of RTL, LOITER, AUTO each time), whether the
mission then completed, and the restart time (new process started -> the client sees it armed in that
mode) as median and p99, with its ratio to the cold start measured in the same run (process started ->
first heartbeat at the client).

    .venv/bin/python benchmarks/kill_restart.py [--kills 20] [--seed 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.autopilot.kill_restart import MODE_NAMES, KillRestartRig  # noqa: E402


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--controller", default="pid", help="the autopilot's controller (default pid)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    results = []
    with tempfile.TemporaryDirectory(prefix="cropwing-kill-") as tmp:
        with KillRestartRig(Path(tmp), seed=args.seed, controller=args.controller) as rig:
            started = time.monotonic()
            # a mission long enough for every kill to land in flight: about 22 s of sim time per item
            rig.start(restart_mode=0, laps=max(2, args.kills // 2))
            cold_start_s = rig.cold_start_s
            for _ in range(args.kills):
                rig.wait_sim_time(rig.sim_time_s + rng.uniform(2.0, 40.0))
                mode = rng.choice(sorted(MODE_NAMES))
                result = rig.kill_and_restart(mode)
                results.append(result)
                if not result.problems and result.mode != "AUTO":
                    rig.client.set_mode("AUTO")  # fly on from the kept item
            completed = rig.fly_on(timeout_s=300.0)
            wall_s = time.monotonic() - started
    n = len(results)
    times = np.array([r.restart_s for r in results if r.restart_s is not None])
    figures = {
        "kills": n,
        "state_files_readable": sum(r.files_readable for r in results),
        "home_kept": sum(r.home_kept for r in results),
        "item_kept": sum(r.item_kept for r in results),
        "mode_as_restart_mode": sum(r.armed and r.mode == r.wanted for r in results),
        "mission_completed": completed,
        "restart_s_median": float(np.median(times)) if len(times) else None,
        "restart_s_p99": float(np.percentile(times, 99)) if len(times) else None,
        "cold_start_s": cold_start_s,
        "wall_s": wall_s,
    }
    if figures["restart_s_median"] is not None:
        figures["restart_vs_cold_start"] = figures["restart_s_median"] / cold_start_s
    if args.json:
        print(json.dumps(figures))
        return 0
    print(f"state files readable {figures['state_files_readable']}/{n}")
    print(f"home kept            {figures['home_kept']}/{n}")
    print(f"item kept            {figures['item_kept']}/{n}")
    print(f"armed in RESTART_MODE {figures['mode_as_restart_mode']}/{n}")
    print(f"mission completed    {'yes' if completed else 'NO'}")
    if figures["restart_s_median"] is not None:
        median, p99 = figures["restart_s_median"], figures["restart_s_p99"]
        print(
            f"restart time         median {median:.3f} s, p99 {p99:.3f} s ({len(times)}/{n} came back; "
            f"median {figures['restart_vs_cold_start']:.2f} x the cold start {cold_start_s:.3f} s)"
        )
    print(f"wall time            {wall_s:.1f} s")
    for index, r in enumerate(results):
        if r.problems or not (r.home_kept and r.item_kept and r.restart_s is not None):
            print(f"  kill {index + 1}: {r}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
