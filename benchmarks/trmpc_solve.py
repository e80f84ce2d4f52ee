"""TRMPC solve-time benchmark: every registered QP back end (autopilot.control.registry.BACKENDS) on
the same closed-loop sequence of QPs, longitudinal and lateral, for every registered weight set.

The sequence: the default TRMPC flies the nonlinear plant with the paper's W noise and a +-10 %
parameter spread, with a new seeded altitude/airspeed/roll reference every 10 s; every MPC tick's
QP data is recorded (2000 per axis by default). Each back end then solves that same sequence; the
time per QP covers writing the data, the solve and reading the first move (Python overhead
included), minimum over --repeats passes to filter preemption. Also: the full control tick (both
axes, target calculation, mixing) against a PID tick, and the offline design time. The last lines
per weight set say whether issue #11's targets are met: the robust QP (DAQP) >= 5x faster than OSQP
(median, both axes) and the full TRMPC tick's median <= 150 us.

    python benchmarks/trmpc_solve.py [--states 2000] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import fields, replace

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.design.build import design
from autopilot.control.factory import make_controller
from autopilot.control.registry import BACKENDS, WEIGHTS
from autopilot.control.trmpc import AxisMpc
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig

#: the back end every other one is compared with, and the one their times are divided by
REFERENCE, BASELINE = "daqp", "osqp"
#: issue #11's acceptance: the robust QP at least this many times faster than BASELINE (median), and
#: the full TRMPC tick's median at most TICK_TARGET_US on the benchmark machine
SPEEDUP_TARGET, TICK_TARGET_US = 5.0, 150.0


def _state(t) -> VehicleState:
    """sim.plant.Truth -> VehicleState: the same fields in the same units."""
    return VehicleState(**{f.name: getattr(t, f.name) for f in fields(VehicleState)})


def record(weights: str, n_qp: int, seed: int = 11):
    """Fly and record (QpData per axis, VehicleState, references) at every MPC tick."""
    ctrl = make_controller("trmpc", weights=weights)
    plant = Plant(load_airframe("mh850"), PlantConfig(seed=seed, disturbance="paper", spread=0.1))
    rng = np.random.default_rng(seed)
    seq = {"lon": [], "lat": []}
    states, refs = [], []
    for axis in ("lon", "lat"):
        mpc = getattr(ctrl, axis)
        solve = mpc.backend.solve

        def spy(data, _solve=solve, _axis=axis):
            # without the condensed form the flight's tick computes with the data: every back end
            # then pays for its own (the time of "writing the data")
            seq[_axis].append(replace(data, condensed=None))
            return _solve(data)

        mpc.backend.solve = spy
    ref = (13.5, 100.0, 0.0)
    k = 0
    while len(seq["lon"]) < n_qp:
        if k % 200 == 0:
            ref = (13.5 + rng.uniform(-1, 1), 100.0 + rng.uniform(-8, 8), math.radians(rng.uniform(-20, 20)))
        s = _state(plant.truth)
        states.append(s)
        refs.append(ref)
        cmd = ctrl.step_attitude(s, *ref)
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=0.05)
        k += 1
    return ctrl, seq, states, refs


def _stats(seconds: np.ndarray) -> dict:
    return {"median_us": float(np.median(seconds) * 1e6), "p99_us": float(np.percentile(seconds, 99) * 1e6)}


def time_backends(ctrl, seq, repeats: int) -> dict:
    out = {}
    for axis in ("lon", "lat"):
        design_axis = getattr(ctrl.artifact, axis)
        data = seq[axis]
        res = {}
        first = {}
        for name in BACKENDS:
            mpc = AxisMpc(design_axis, ctrl.variant, BACKENDS[name])
            best = np.full(len(data), np.inf)
            fails, moves = 0, []
            for rep in range(repeats):
                for i, d in enumerate(data):
                    t0 = time.perf_counter()
                    r = mpc.backend.solve(d)
                    best[i] = min(best[i], time.perf_counter() - t0)
                    if rep == 0:
                        fails += r.dv0 is None
                        moves.append(r.dv0)
            first[name] = moves
            res[name] = {**_stats(best), "fails": int(fails)}
        for name in BACKENDS:
            errs = [
                np.max(np.abs(a - b) * mpc.du)
                for a, b in zip(first[name], first[REFERENCE], strict=True)
                if a is not None and b is not None
            ]
            res[name][f"max_dv0_vs_{REFERENCE}"] = float(max(errs)) if errs else None
            res[name][f"ratio_to_{BASELINE}_median"] = res[name]["median_us"] / res[BASELINE]["median_us"]
        out[axis] = res
    return out


def time_tick(weights: str, states, refs, repeats: int) -> dict:
    """Full control ticks (both axes, targets, mixing) on MPC ticks, against PID ticks."""
    result = {}
    for kind in ("trmpc", "pid"):
        best = None
        for _ in range(repeats):
            ctrl = make_controller(kind, weights=weights)
            times = []
            for s, ref in zip(states, refs, strict=True):
                t0 = time.perf_counter()
                ctrl.step_attitude(s, *ref)
                times.append(time.perf_counter() - t0)
            arr = np.array(times[::2])  # the MPC runs on every second board tick
            best = arr if best is None else np.minimum(best, arr)
        result[kind] = _stats(best)
    result["ratio_trmpc_to_pid"] = result["trmpc"]["median_us"] / result["pid"]["median_us"]
    return result


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--states", type=int, default=2000, help="QPs per axis in the sequence (default 2000)")
    p.add_argument("--repeats", type=int, default=3, help="passes per back end; the per-QP minimum is kept")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = p.parse_args(argv)
    if args.states < 10 or args.repeats < 1:
        print(
            f"trmpc_solve: --states must be >= 10 and --repeats >= 1 (got {args.states}, {args.repeats})",
            file=sys.stderr,
        )
        return 2
    report = {"states": args.states, "repeats": args.repeats}
    for weights in WEIGHTS:
        ctrl, seq, states, refs = record(weights, args.states)
        report[weights] = {
            "qp": time_backends(ctrl, seq, args.repeats),
            "tick": time_tick(weights, states, refs, args.repeats),
        }
        t0 = time.perf_counter()
        design("mh850", weights)
        report[weights]["design_seconds"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(report))
        return 0
    for weights in WEIGHTS:
        r = report[weights]
        print(f"== weights {weights} ({args.states} QPs per axis, min of {args.repeats})")
        for axis in ("lon", "lat"):
            for name in BACKENDS:
                b = r["qp"][axis][name]
                dv0 = b[f"max_dv0_vs_{REFERENCE}"]
                err = "-" if dv0 is None else f"{dv0:.1e}"
                print(
                    f"  {axis} {name:8s} median {b['median_us']:8.1f} us  p99 {b['p99_us']:8.1f} us  "
                    f"fails {b['fails']:4d}  max|dv0-{REFERENCE}| {err}  "
                    f"ratio to {BASELINE} {b[f'ratio_to_{BASELINE}_median']:.3f}"
                )
        t = r["tick"]
        print(
            f"  full tick: TRMPC median {t['trmpc']['median_us']:.1f} us "
            f"p99 {t['trmpc']['p99_us']:.1f} us; PID median {t['pid']['median_us']:.1f} us; "
            f"ratio {t['ratio_trmpc_to_pid']:.1f}"
        )
        speedups = [1.0 / r["qp"][axis][REFERENCE][f"ratio_to_{BASELINE}_median"] for axis in ("lon", "lat")]
        qp_ok = min(speedups) >= SPEEDUP_TARGET
        tick_ok = t["trmpc"]["median_us"] <= TICK_TARGET_US
        verdict = {True: "met", False: "NOT met"}
        print(
            f"  targets: {REFERENCE} {speedups[0]:.1f}x / {speedups[1]:.1f}x faster than {BASELINE} "
            f"(lon / lat, >= {SPEEDUP_TARGET:.0f}x: {verdict[qp_ok]}); TRMPC tick median "
            f"{t['trmpc']['median_us']:.1f} us (<= {TICK_TARGET_US:.0f} us: {verdict[tick_ok]})"
        )
        print(f"  offline design (models + both axes): {r['design_seconds']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
