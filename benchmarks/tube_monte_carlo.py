"""Tube Monte Carlo: every TRMPC variant, the PID and the LQR on the same seeded manoeuvres on the
nonlinear plant, with the paper's additive W and a +-spread of airspeed, mass and inertia.

Per controller and axis it prints what each measured at every MPC tick (autopilot/control/api.py
AxisFigures): tube containment (x - z in the variant's own error set), ticks with the state outside
X, with the demanded input outside U, QP fallbacks and ticks whose plan needed slack. PID and LQR
have no tube (containment "-", not measured) and count X and U the same way
(autopilot/control/bounds.py). "X-outside ticks" is counted here, independently of every
controller, from the plant's truth at every second board tick (the MPC's rate; h excluded).

    python benchmarks/tube_monte_carlo.py [--runs 200] [--spread 0.1] [--wind 3] [--turbulence light]
        [--weights default] [--disturbance-gain L] [--json]

``--disturbance-gain 0`` flies the TRMPC and the LQR without the offset-free disturbance estimate
(autopilot/control/tracking.py), the comparison that shows what it removes.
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
from autopilot.control.registry import VARIANTS
from sim.airframe import load_airframe
from sim.plant import Plant, PlantConfig

SECONDS, BOARD_DT = 12.0, 0.05


def _state(t) -> VehicleState:
    return VehicleState(**{f.name: getattr(t, f.name) for f in fields(VehicleState)})


def fly(ctrl, cfg: PlantConfig, refs: tuple[float, float, float]) -> tuple[int, bool]:
    """Fly one run; returns (the MPC-rate ticks whose (u, alpha, theta, q | v, p, r, phi) left X,
    whether the aircraft crashed)."""
    plant = Plant(load_airframe("mh850"), cfg)
    trim, lon, lat = ctrl.artifact.trim, ctrl.artifact.lon, ctrl.artifact.lat
    outside = 0
    for k in range(int(round(SECONDS / BOARD_DT))):
        s = _state(plant.truth)
        if k % 2 == 0:
            x_lon = (
                s.u_mps - trim.u_mps,
                s.alpha_rad - trim.alpha_rad,
                s.pitch_rad - trim.theta_rad,
                s.q_radps,
            )
            x_lat = (s.v_mps, s.p_radps, s.r_radps, s.roll_rad)
            outside += any(abs(a) > b for a, b in zip(x_lon, lon.x_max[:4], strict=True)) or any(
                abs(a) > b for a, b in zip(x_lat, lat.x_max, strict=True)
            )
        cmd = ctrl.step_attitude(s, *refs)
        plant.step(cmd.elevon_right_rad, cmd.elevon_left_rad, cmd.throttle, duration=BOARD_DT)
        if plant.truth.crashed:
            break
    return outside, bool(plant.truth.crashed)


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--spread", type=float, default=0.1)
    p.add_argument("--wind", type=float, default=0.0, help="steady wind from the north, m/s")
    p.add_argument("--turbulence", default="none")
    p.add_argument("--weights", default="default")
    p.add_argument(
        "--disturbance-gain",
        type=float,
        default=None,
        help="observer gain L of the offset-free estimate (0: off; default the controller's)",
    )
    p.add_argument("--artifact", default=None, help="a design artifact instead of the shipped one")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rng = np.random.default_rng(2024)
    manoeuvres = [
        (rng.uniform(-8, 8), rng.uniform(-1, 1), math.radians(rng.uniform(-20, 20))) for _ in range(args.runs)
    ]
    kinds = [("trmpc", v) for v in VARIANTS.names] + [("pid", None), ("lqr", None)]
    out = {}
    for kind, variant in kinds:
        ctrl = make_controller(kind, variant=variant or "mayne", weights=args.weights, artifact=args.artifact)
        if args.disturbance_gain is not None and hasattr(ctrl, "tracking"):
            ctrl.tracking.gain = args.disturbance_gain
        totals: dict = {"x_outside_ticks": 0, "crashed": 0, "fallbacks": 0, "solves": 0}
        for seed, (dh, dv, phi) in enumerate(manoeuvres):
            ctrl.reset()
            cfg = PlantConfig(
                seed=seed,
                disturbance="paper",
                spread=args.spread,
                wind_ned=(-args.wind, 0.0, 0.0),
                turbulence=args.turbulence,
            )
            refs = (ctrl.artifact.trim.airspeed_mps + dv, 100.0 + dh, phi)
            outside, crashed = fly(ctrl, cfg, refs)
            totals["x_outside_ticks"] += outside
            totals["crashed"] += crashed
            totals["fallbacks"] += ctrl.status.qp_fallbacks
            totals["solves"] += ctrl.status.qp_solves
            for axis, f in ctrl.status.axes.items():
                a = totals.setdefault(
                    axis, {"tube_ticks": 0, "contained": 0, "x": 0, "u": 0, "fallbacks": 0, "soft": 0}
                )
                a["tube_ticks"] += f.tube_ticks
                a["contained"] += f.contained
                a["x"] += f.x_violations
                a["u"] += f.u_violations
                a["fallbacks"] += f.fallbacks
                a["soft"] += f.soft_ticks
        for axis in ("lon", "lat"):
            if axis in totals:
                a = totals[axis]
                a["containment_pct"] = 100.0 * a["contained"] / a["tube_ticks"] if a["tube_ticks"] else None
        name = kind if variant is None else f"trmpc-{variant}"
        out[name] = totals
        if not args.json:
            line = (
                f"{name:14s} X-outside ticks {totals['x_outside_ticks']:5d}  fallbacks {totals['fallbacks']}"
                f"  crashed {totals['crashed']}"
            )
            for axis in ("lon", "lat"):
                if axis in totals:
                    a = totals[axis]
                    pct = a["containment_pct"]
                    tube = "-" if pct is None else f"{pct:.2f} %"
                    line += f"  {axis}: tube {tube} X {a['x']} U {a['u']}"
                    line += f" fb {a['fallbacks']} soft {a['soft']}"
            print(line)
    if args.json:
        print(json.dumps({"settings": vars(args), "controllers": out}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
