"""The one-step disturbance that actually acts on the tube's error dynamics, measured on the nonlinear
plant, per state and per phase, against the design's W.

With u = v0 + K (x - z0) and the nominal prediction z+ = A z0 + B v0 + d (trmpc.AxisMpc), the error
e = x - z obeys e+ = A_K (x - z0) + w with

    w_k = x_{k+1} - (A x_k + B u_k + d_k),

u_k the input actually applied and d_k the offset-free estimate the controller used (tracking.py), all
in the controller's own deviation coordinates (h~ of x_k moved into the anchor of tick k+1). The tube
contains e at every tick only if w stays in W (F is RPI for W), so this script flies the same seeded
manoeuvres as benchmarks/tube_monte_carlo.py with the TRMPC (variant ``mayne`` by default), records
w_k at every MPC tick and prints, per axis and state, max |w_j| and its 99.9th percentile as a multiple
of the design's w_max (the artifact's ``w_max``), by phase:

- ``start``: the first 1 s (the plant's trim at its own spread differs from the design's);
- ``step``: an altitude, airspeed or roll step still being flown (|h~| > 1 m, |V - V_ref| > 0.3 m/s or
  |phi - phi_ref| > 2 deg);
- ``level`` / ``turn``: settled, |phi_ref| below / above 5 deg.

    python benchmarks/tube_residual.py [--runs 20] [--spread 0.1] [--wind 3] [--turbulence none]
        [--variant mayne] [--weights default] [--manoeuvres mixed|lanes|turns|steps]
        [--seeds-from 0] [--manoeuvre-seed 2024] [--artifact PATH] [--json]

It also prints, per axis, the fraction of ticks with w in the artifact's W, with x - z in the tube
(the controller's own count) and the ticks outside X by state.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import fields

import numpy as np

from autopilot.control.api import VehicleState
from autopilot.control.factory import make_controller
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig

SECONDS, BOARD_DT = 12.0, 0.05
#: the plant's physics step (s, sim/plant.py DT): the surfaces slew once per step
PHYSICS_DT = 0.01
PHASES = ("start", "step", "level", "turn")


def _state(t) -> VehicleState:
    return VehicleState(**{f.name: getattr(t, f.name) for f in fields(VehicleState)})


class Recorder:
    """Wraps one AxisMpc's ``control`` and keeps (x, u applied, d, z_pred before the tick) per tick."""

    def __init__(self, mpc):
        self.mpc, self.rows = mpc, []
        self._control = mpc.control

        def control(x, xs, us, d=None):
            u, ok, t = self._control(x, xs, us, d)
            self.rows.append(
                {
                    "x": np.array(x, float),
                    "u": np.array(u, float),
                    "d": np.zeros_like(x) if d is None else np.array(d, float),
                    "xs": np.array(xs, float),
                }
            )
            return u, ok, t

        mpc.control = control


def manoeuvre_list(kind: str, runs: int, seed: int = 2024) -> list[tuple[float, float, float]]:
    """(altitude step m, airspeed step m/s, roll rad) per run; ``mixed`` with seed 2024 is
    tube_monte_carlo.py's."""
    rng = np.random.default_rng(seed)
    out = [(rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))) for _ in range(runs)]
    if kind == "lanes":
        return [(0.0, 0.0, 0.0)] * runs
    if kind == "turns":
        return [(0.0, 0.0, phi) for _, _, phi in out]
    if kind == "steps":
        return [(dh, dv, 0.0) for dh, dv, _ in out]
    return out


def fly_one(ctrl, cfg: PlantConfig, refs) -> dict:
    plant = Plant(load_airframe(ctrl.artifact.airframe), cfg)
    rec_lon, rec_lat = Recorder(ctrl.lon), Recorder(ctrl.lat)
    anchors, phases = [], []
    for _ in range(int(round(SECONDS / BOARD_DT))):
        s = _state(plant.truth)
        n_before = len(rec_lon.rows)
        cmd = ctrl.step_attitude(s, *refs)
        if len(rec_lon.rows) > n_before:
            anchors.append(s.altitude_m - rec_lon.rows[-1]["x"][4])
            settled_h = abs(s.altitude_m - refs[1]) <= 1.0
            settled_v = abs(s.airspeed_mps - refs[0]) <= 0.3
            settled_phi = abs(s.roll_rad - refs[2]) <= math.radians(2.0)
            if s.time_s < 1.0:
                phases.append("start")
            elif not (settled_h and settled_v and settled_phi):
                phases.append("step")
            else:
                phases.append("turn" if abs(refs[2]) > math.radians(5.0) else "level")
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=BOARD_DT)
        if plant.truth.crashed:
            break
    ctrl.lon.control = rec_lon._control
    ctrl.lat.control = rec_lat._control
    out = {}
    for name, rec in (("lon", rec_lon), ("lat", rec_lat)):
        axis = getattr(ctrl.artifact, name)
        ws = []
        for k in range(len(rec.rows) - 1):
            a, b = rec.rows[k], rec.rows[k + 1]
            x_k = a["x"].copy()
            if name == "lon":  # x_k's h~ in the anchor of tick k+1
                x_k[4] += anchors[k] - anchors[k + 1]
            ws.append(b["x"] - axis.ad @ x_k - axis.bd @ a["u"] - a["d"])
        out[name] = (np.array(ws), phases[:-1])
    # per tick: the largest elevon change the tick commands (rad), against what the surfaces slew in
    # the first physics step (a larger change reaches the surface late: an input error the model lacks)
    de = np.array([r["u"][1] for r in rec_lon.rows])
    da = np.array([r["u"][0] for r in rec_lat.rows])
    n = min(len(de), len(da))
    ddu = np.maximum(np.abs(np.diff(de[:n]) + np.diff(da[:n])), np.abs(np.diff(de[:n]) - np.diff(da[:n])))
    out["elevon_step"] = (np.concatenate([[0.0], ddu])[: n - 1], phases[: n - 1])
    return out


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--spread", type=float, default=0.1)
    p.add_argument("--wind", type=float, default=3.0, help="steady wind from the north, m/s")
    p.add_argument("--turbulence", default="none")
    p.add_argument("--disturbance", default="paper", choices=("paper", "none"))
    p.add_argument("--variant", default="mayne")
    p.add_argument("--weights", default="default")
    p.add_argument("--manoeuvres", default="mixed", choices=("mixed", "lanes", "turns", "steps"))
    p.add_argument("--artifact", default=None, help="a design artifact instead of the shipped one")
    p.add_argument(
        "--seeds-from",
        type=int,
        default=0,
        help="first plant seed (the runs use seeds N..N+runs-1; 0..199 are tube_monte_carlo.py's)",
    )
    p.add_argument(
        "--manoeuvre-seed",
        type=int,
        default=2024,
        help="seed of the manoeuvre draw (2024: tube_monte_carlo.py's)",
    )
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    ctrl = make_controller("trmpc", variant=args.variant, weights=args.weights, artifact=args.artifact)
    per_axis: dict[str, dict[str, list]] = {
        "lon": {ph: [] for ph in PHASES},
        "lat": {ph: [] for ph in PHASES},
    }
    steps: dict[str, list] = {ph: [] for ph in PHASES}
    for run, (dh, dv, phi) in enumerate(manoeuvre_list(args.manoeuvres, args.runs, args.manoeuvre_seed)):
        seed = args.seeds_from + run
        ctrl.reset()
        cfg = PlantConfig(
            seed=seed,
            disturbance=args.disturbance,
            spread=args.spread,
            wind_ned=(-args.wind, 0.0, 0.0),
            turbulence=args.turbulence,
            airspeed=ctrl.artifact.trim.airspeed_mps,
        )
        refs = (ctrl.artifact.trim.airspeed_mps + dv, 100.0 + dh, phi)
        res = fly_one(ctrl, cfg, refs)
        for name, (ws, phases) in res.items():
            if name == "elevon_step":
                for step, ph in zip(ws, phases, strict=True):
                    steps[ph].append(step)
                continue
            for w, ph in zip(ws, phases, strict=True):
                per_axis[name][ph].append(w)
    report: dict = {"settings": vars(args), "axes": {}}
    for name in ("lon", "lat"):
        axis = getattr(ctrl.artifact, name)
        w_max = np.asarray(axis.w_max, float)
        fig = ctrl.status.axes[name]
        rows = {}
        all_w = np.array([w for ph in PHASES for w in per_axis[name][ph]])
        for ph in (*PHASES, "all"):
            ws = all_w if ph == "all" else np.array(per_axis[name][ph])
            if len(ws) == 0:
                continue
            ratio = np.abs(ws) / w_max
            rows[ph] = {
                "ticks": len(ws),
                "max": np.max(np.abs(ws), axis=0).tolist(),
                "p999": np.quantile(np.abs(ws), 0.999, axis=0).tolist(),
                "p99": np.quantile(np.abs(ws), 0.99, axis=0).tolist(),
                "in_w_pct": float(100.0 * np.mean(np.all(ratio <= 1.0, axis=1))),
            }
        report["axes"][name] = {
            "states": list(axis.states),
            "w_max": w_max.tolist(),
            "tube": np.asarray(axis.f_support, float).tolist(),
            "phases": rows,
            "last_run_containment_pct": 100.0 * fig.contained / fig.tube_ticks if fig.tube_ticks else None,
        }
    slew = load_airframe(ctrl.artifact.airframe).surface_rate_radps * PHYSICS_DT
    report["elevon_step"] = {
        ph: {
            "max_deg": math.degrees(max(v)),
            "slewed_pct": 100.0 * float(np.mean(np.array(v) > slew + 1e-12)),
        }
        for ph, v in steps.items()
        if v
    }
    report["slew_per_physics_step_deg"] = math.degrees(slew)
    if args.json:
        print(json.dumps(report))
        return 0
    print(
        "elevon command change per MPC tick (the surfaces slew "
        f"{report['slew_per_physics_step_deg']:.1f} deg per physics step):"
    )
    for ph, r in report["elevon_step"].items():
        print(f"  {ph:5s} max {r['max_deg']:5.1f} deg, ticks beyond one step's slew {r['slewed_pct']:5.1f} %")
    for name in ("lon", "lat"):
        a = report["axes"][name]
        w_text = np.array2string(np.array(a["w_max"]), precision=2)
        print(f"{name}: states {a['states']}  design w_max {w_text}")
        for ph, r in a["phases"].items():
            mx = np.array(r["max"]) / np.array(a["w_max"])
            p9 = np.array(r["p999"]) / np.array(a["w_max"])
            print(
                f"  {ph:5s} ticks {r['ticks']:6d}  w in W {r['in_w_pct']:5.1f} %  "
                f"max|w|/w_max {np.array2string(mx, precision=3, max_line_width=200)}  "
                f"p99.9/w_max {np.array2string(p9, precision=3, max_line_width=200)}"
            )
            print(f"        max|w| {np.array2string(np.array(r['max']), precision=3, max_line_width=200)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
