"""SITL speed: the real-time factor of the whole SITL on the default survey, and its cost per tick.

Runs `cropwing sim --speed max` and `cropwing autopilot` as processes on free loopback ports, uploads
the planner's default survey with pymavlink, arms, flies it to the end in lockstep and prints:

- the real-time factor (simulated seconds per wall second, from arming to mission complete);
- the autopilot's wall time per board tick split into link (plant-link parse + answer), navigation/
  guidance and control, as median and p99 (from the autopilot's timing line on exit);
- the ratio against a baseline measured in the same run: the same survey flown in one process
  (sim.plant.Plant stepping the autopilot's vehicle core directly, no sockets, no MAVLink), which
  bounds what the lockstep link costs.

Usage: python benchmarks/sitl_speed.py [--controller trmpc|pid|lqr] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import socket
import subprocess
import sys
import threading
import time

import numpy as np
from pymavlink import mavutil


def _free_port(kind=socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Child:
    def __init__(self, args: list[str], ready: str):
        self.p = subprocess.Popen(
            [sys.executable, "-m", "gcs.cli", *args],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: list[str] = []
        self.ready = threading.Event()
        self.match = None
        self._pattern = re.compile(ready)
        threading.Thread(target=self._read, daemon=True).start()
        if not self.ready.wait(60):
            self.stop()
            raise RuntimeError(f"{args[0]} did not start: {''.join(self.lines)[-1000:]}")

    def _read(self):
        for line in self.p.stderr:
            self.lines.append(line)
            if self.match is None and (m := self._pattern.search(line)):
                self.match = m
                self.ready.set()
        self.ready.set()

    def stop(self) -> str:
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(15)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        time.sleep(0.2)
        return "".join(self.lines)


def fly_sitl(controller: str, items, state_dir: str) -> dict:
    sim = _Child(
        [
            "sim",
            "--listen",
            "tcp:127.0.0.1:0",
            "--speed",
            "max",
            "--disturbance",
            "paper",
            "--spread",
            "0.1",
            "--seed",
            "1",
        ],
        r"127\.0\.0\.1:(\d+)",
    )
    gcs_port = _free_port()
    ap = None
    try:
        ap = _Child(
            [
                "autopilot",
                "--sim",
                f"tcp:127.0.0.1:{sim.match.group(1)}",
                "--gcs",
                f"udpout:127.0.0.1:{gcs_port}",
                "--api",
                "none",
                "--controller",
                controller,
                "--state-dir",
                state_dir,
            ],
            "ready",
        )
        conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{gcs_port}", source_system=255, source_component=190, dialect="ardupilotmega"
        )
        if conn.wait_heartbeat(timeout=15) is None:
            raise RuntimeError("no heartbeat from the autopilot")
        conn.mav.mission_count_send(1, 1, len(items), 0)
        while True:
            m = conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=5)
            if m is None:
                raise RuntimeError("mission upload stalled")
            if m.get_type() == "MISSION_ACK":
                break
            it = items[m.seq]
            conn.mav.mission_item_int_send(
                1,
                1,
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                it.param1,
                it.param2,
                it.param3,
                it.param4,
                it.x,
                it.y,
                it.z,
                0,
            )
        conn.set_mode("AUTO")
        conn.arducopter_arm()
        armed_at = None
        start_ms = end_ms = None
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            m = conn.recv_match(
                type=["HEARTBEAT", "MISSION_CURRENT", "GLOBAL_POSITION_INT"], blocking=True, timeout=1
            )
            if m is None:
                continue
            kind = m.get_type()
            if kind == "HEARTBEAT" and armed_at is None and m.base_mode & 128:
                armed_at = time.monotonic()
            elif kind == "GLOBAL_POSITION_INT" and armed_at is not None:
                start_ms = m.time_boot_ms if start_ms is None else start_ms
                end_ms = m.time_boot_ms
            elif kind == "MISSION_CURRENT" and armed_at is not None and m.mission_state == 5:
                break
        wall = time.monotonic() - armed_at
        conn.close()
    finally:
        log = ap.stop() if ap is not None else ""
        sim.stop()
    timing = {k: float(v) for k, v in re.findall(r"(\w+_us_\w+)=([\d.]+)", log)}
    ticks = re.search(r"timing ticks=(\d+)", log)
    sim_s = int(ticks.group(1)) * 0.05 if ticks else (end_ms - start_ms) * 1e-3
    return {"sim_s": sim_s, "wall_s": wall, "rtf": sim_s / wall, **timing}


def fly_in_process(controller: str, items) -> dict:
    """The baseline: the same survey with the plant and the vehicle core in one process."""
    from autopilot.cli import CONTROLLERS, controller_factory, pid_defaults
    from autopilot.estimator import TruthEstimator, TruthSample
    from autopilot.mission.items import MissionItem
    from autopilot.mission.store import MissionStore
    from autopilot.modes import Identity
    from autopilot.params import Params, pid_specs
    from autopilot.vehicle import Vehicle
    from sim.airframe import load_airframe
    from sim.plant import Plant, PlantConfig

    params = Params(pid_specs(pid_defaults()))
    params.set("CTRL_TYPE", CONTROLLERS.index(controller))
    store = MissionStore(None)
    store.replace(
        [
            MissionItem(
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                it.param1,
                it.param2,
                it.param3,
                it.param4,
                it.x,
                it.y,
                it.z,
            )
            for it in items
        ]
    )
    vehicle = Vehicle(params, store, Identity.ARDUPILOT, controller_factory(), TruthEstimator(1), [])
    vehicle.set_plant(True)
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=1, disturbance="paper", spread=0.1))
    t = plant.truth
    per_tick = []
    started = False
    t0 = time.perf_counter()
    while t.time_s < 3600:
        a = time.perf_counter()
        vehicle.observe(
            TruthSample(
                t.time_s,
                t.quaternion,
                t.p_radps,
                t.q_radps,
                t.r_radps,
                t.lat_deg,
                t.lon_deg,
                t.alt_amsl_m,
                t.velocity_ned_mps,
                t.airspeed_mps,
            ),
            None,
        )
        if not started:
            vehicle.commander.armed = True
            vehicle.handle(0, None, _mode_auto(), 0.0)
            started = True
        command, _ = vehicle.control()
        per_tick.append(time.perf_counter() - a)
        if vehicle.navigator.complete:
            break
        t = plant.step(command.elevon_right_rad, command.elevon_left_rad, command.throttle)
    wall = time.perf_counter() - t0
    return {
        "sim_s": t.time_s,
        "wall_s": wall,
        "rtf": t.time_s / wall,
        "core_us_median": float(np.median(per_tick) * 1e6),
        "core_us_p99": float(np.percentile(per_tick, 99) * 1e6),
    }


def _mode_auto():
    from pymavlink.dialects.v20 import ardupilotmega as mav

    msg = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, 10, 0, 0, 0, 0, 0)
    msg._header = mav.MAVLink_header(msg.id, srcSystem=255, srcComponent=190)
    return msg


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", default="trmpc", choices=("trmpc", "pid", "lqr"))
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args()
    import tempfile

    import gcs.planning as planning

    items = planning.plan_survey(planning.default_scenario()).items
    with tempfile.TemporaryDirectory() as state_dir:
        sitl = fly_sitl(args.controller, items, state_dir)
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
        f"baseline, one process, no MAVLink: {base['rtf']:.1f}x real time; core per tick median "
        f"{base['core_us_median']:.1f} us, p99 {base['core_us_p99']:.1f} us"
    )
    print(f"ratio SITL / baseline real-time factor: {out['rtf_ratio_sitl_over_baseline']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
