"""Plant speed: the bare 0.01 s RK4 step (compiled scalar kernel vs a plain numpy version of the same
equations, measured side by side), the in-process board tick, and the HIL lockstep loop over loopback
TCP with a minimal responder.

    python benchmarks/plant_step.py [--steps 20000] [--ticks 4000] [--json]

Prints median and p99 per step/tick, the real-time factor (simulated time / wall time, from the
median), and ratios against the baseline measured in the same run. Targets: bare plant >= 1000x
real time on one core, HIL loop >= 300x.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import socket
import struct
import subprocess
import sys
import time

import numpy as np
from scipy.constants import g as GRAVITY_MPS2

from mavwire import hil
from mavwire.dialect import mav
from sim import dynamics as dyn
from sim import mavframe as mf
from sim.airframe import load_airframe
from sim.atmosphere import isa_density
from sim.framing import FrameScanner
from sim.plant import Plant, PlantConfig

DT = 0.01


# ---- the baseline: the same equations written the plain numpy way (arrays, matrices, np.cross) ------
def numpy_derivative(x, de, da, dt, af, alt_ref):
    """B&M 6-DOF derivative with numpy arrays (first-edition propeller model only, still air)."""
    lo, la = af.longitudinal, af.lateral
    e0, e1, e2, e3 = x[6:10]
    rot = np.array(
        [
            [e1**2 + e0**2 - e2**2 - e3**2, 2 * (e1 * e2 - e3 * e0), 2 * (e1 * e3 + e2 * e0)],
            [2 * (e1 * e2 + e3 * e0), e2**2 + e0**2 - e1**2 - e3**2, 2 * (e2 * e3 - e1 * e0)],
            [2 * (e1 * e3 - e2 * e0), 2 * (e2 * e3 + e1 * e0), e3**2 + e0**2 - e1**2 - e2**2],
        ]
    )
    vel, omega = x[3:6], x[10:13]
    va = np.linalg.norm(vel)
    alpha, beta = np.arctan2(vel[2], vel[0]), np.arcsin(vel[1] / va)
    rho = isa_density(alt_ref - x[2])
    qbar, s, b, c = 0.5 * rho * va**2, af.wing_area_m2, af.span_m, af.chord_m
    p, q, r = omega
    m_bl, a0 = af.blend_rate_per_rad, af.alpha0_rad
    ex1, ex2 = np.exp(-m_bl * (alpha - a0)), np.exp(m_bl * (alpha + a0))
    sigma = (1 + ex1 + ex2) / ((1 + ex1) * (1 + ex2))
    cl_lin = lo["c_l0"] + lo["c_l_alpha"] * alpha
    cl = (1 - sigma) * cl_lin + sigma * 2 * np.sign(alpha) * np.sin(alpha) ** 2 * np.cos(alpha)
    cd = lo["c_d_p"] + cl_lin**2 / (np.pi * af.oswald * af.aspect_ratio)
    lift = qbar * s * (cl + lo["c_l_q"] * c * q / (2 * va) + lo["c_l_de"] * de)
    drag = qbar * s * (cd + lo["c_d_q"] * c * q / (2 * va) + lo["c_d_de"] * abs(de))

    def lateral(k: str) -> float:
        """The side-force (y), roll (l) or yaw (n) coefficient: one linear model for all three."""
        return (
            la[f"c_{k}0"]
            + la[f"c_{k}_beta"] * beta
            + la[f"c_{k}_p"] * b * p / (2 * va)
            + la[f"c_{k}_r"] * b * r / (2 * va)
            + la[f"c_{k}_da"] * da
        )

    side = qbar * s * lateral("y")
    pr = af.propulsion
    thrust = 0.5 * rho * pr["s_prop_m2"] * pr["c_prop"] * ((pr["k_motor_mps"] * dt) ** 2 - va**2)
    gravity = rot.T @ np.array([0.0, 0.0, GRAVITY_MPS2 * af.mass_kg])
    ca, sa = np.cos(alpha), np.sin(alpha)
    force = gravity + np.array([-ca * drag + sa * lift + thrust, side, -sa * drag - ca * lift])
    moment = np.array(
        [
            qbar * s * b * lateral("l"),
            qbar
            * s
            * c
            * (lo["c_m0"] + lo["c_m_alpha"] * alpha + lo["c_m_q"] * c * q / (2 * va) + lo["c_m_de"] * de),
            qbar * s * b * lateral("n"),
        ]
    )
    inertia = np.array([[af.jx_kgm2, 0, -af.jxz_kgm2], [0, af.jy_kgm2, 0], [-af.jxz_kgm2, 0, af.jz_kgm2]])
    qmat = 0.5 * np.array([[0, -p, -q, -r], [p, 0, r, -q], [q, -r, 0, p], [r, q, -p, 0]])
    return np.concatenate(
        [
            rot @ vel,
            np.cross(vel, omega) + force / af.mass_kg,
            qmat @ x[6:10],
            np.linalg.solve(inertia, moment - np.cross(omega, inertia @ omega)),
        ]
    )


def numpy_rk4(x, de, da, dt, af, alt_ref):
    k1 = numpy_derivative(x, de, da, dt, af, alt_ref)
    k2 = numpy_derivative(x + 0.5 * DT * k1, de, da, dt, af, alt_ref)
    k3 = numpy_derivative(x + 0.5 * DT * k2, de, da, dt, af, alt_ref)
    k4 = numpy_derivative(x + DT * k3, de, da, dt, af, alt_ref)
    x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    x[6:10] /= np.linalg.norm(x[6:10])
    return x


# ---- measurements ----------------------------------------------------------------------------------
def _stats(samples_s: list[float], sim_dt: float) -> dict:
    a = np.array(samples_s)
    med, p99 = float(np.median(a)), float(np.percentile(a, 99))
    return {"median_us": med * 1e6, "p99_us": p99 * 1e6, "realtime_factor": sim_dt / med}


def bench_kernel(af, steps: int) -> dict:
    prm = af.vector()
    plant = Plant(af, PlantConfig(home=(45.0, 8.0, 0.0)))
    tr = plant.trim
    x = plant.state
    surf = np.array([tr.elevon_right, tr.elevon_left, tr.throttle])
    cmd, wind = surf.copy(), np.zeros(3)
    g_state, gust, aux, noise = np.zeros(dyn.N_GUST_STATE), np.zeros(3), np.zeros(dyn.N_AUX), np.zeros((1, 3))
    dyn.integrate(x, surf, cmd, prm, 0.0, wind, 0.0, g_state, gust, noise, 1, DT, aux)  # compiled already
    samples = []
    clock = time.perf_counter
    for _ in range(steps):
        t0 = clock()
        dyn.integrate(x, surf, cmd, prm, 0.0, wind, 0.0, g_state, gust, noise, 1, DT, aux)
        samples.append(clock() - t0)
    return _stats(samples, DT)


def bench_numpy(af, steps: int) -> tuple[dict, float]:
    plant = Plant(af, PlantConfig(home=(45.0, 8.0, 0.0)))
    tr = plant.trim
    x0 = plant.state
    # agreement check: 100 steps of each from the same trim with a small elevator offset
    de, da = tr.elevator + math.radians(1.0), math.radians(0.5)
    xn = x0.copy()
    for _ in range(100):
        xn = numpy_rk4(xn, de, da, tr.throttle, af, 0.0)
    xk = x0.copy()
    surf = np.array([de + da, de - da, tr.throttle])
    dyn.integrate(
        xk,
        surf,
        surf.copy(),
        af.vector(),
        0.0,
        np.zeros(3),
        0.0,
        np.zeros(dyn.N_GUST_STATE),
        np.zeros(3),
        np.zeros((1, 3)),
        100,
        DT,
        np.zeros(dyn.N_AUX),
    )
    diff = float(np.max(np.abs(xn - xk)))
    samples = []
    x = x0.copy()
    for _ in range(steps):
        t0 = time.perf_counter()
        x = numpy_rk4(x, tr.elevator, 0.0, tr.throttle, af, 0.0)
        samples.append(time.perf_counter() - t0)
    return _stats(samples, DT), diff


def bench_board_tick(af, ticks: int) -> dict:
    plant = Plant(af, PlantConfig())
    tr = plant.trim
    samples = []
    for _ in range(ticks):
        t0 = time.perf_counter()
        plant.step(tr.elevon_right, tr.elevon_left, tr.throttle, duration=0.05)
        samples.append(time.perf_counter() - t0)
    return _stats(samples, 0.05)


def _trim_controls(af) -> list[float]:
    """HIL_ACTUATOR_CONTROLS.controls holding the plant at trim (mavwire.hil scaling)."""
    tr = Plant(af, PlantConfig()).trim
    controls = [0.0] * 16
    controls[hil.ELEVON_RIGHT] = tr.elevon_right / hil.SURFACE_FULL_SCALE_RAD
    controls[hil.ELEVON_LEFT] = tr.elevon_left / hil.SURFACE_FULL_SCALE_RAD
    controls[hil.THROTTLE] = tr.throttle
    return controls


def bench_hil(af, ticks: int) -> dict:
    """`cropwing sim --speed max` as a child process; this process answers every HIL_SENSOR at once
    with the trim controls, in lockstep, armed."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "sim", "--listen", "tcp:127.0.0.1:0", "--speed", "max"],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        port = None
        for line in proc.stderr:
            m = re.match(r"sim: listening on tcp:[\d.]+:(\d+)", line)
            if m:
                port = int(m.group(1))
                break
        if port is None:
            raise RuntimeError("sim did not start")
        sock = socket.create_connection(("127.0.0.1", port))
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        enc, scanner = mf.Encoder(1, 1), FrameScanner()
        # HEARTBEAT wire order: custom_mode, type, autopilot, base_mode, system_status, mavlink_version
        heartbeat = struct.pack("<IBBBBB", 0, mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_GENERIC, 0, 0, 3)
        sock.sendall(enc.frame(mf.MSG_HEARTBEAT, heartbeat))
        controls = _trim_controls(af)
        flags = mav.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
        mode = mav.MAV_MODE_FLAG_SAFETY_ARMED | mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        samples, last, first_usec, usec, start = [], None, None, 0, None
        while len(samples) < ticks:
            data = sock.recv(65536)
            if not data:
                raise RuntimeError("sim closed the link")
            for frame in scanner.feed(data):
                if frame.msgid != mf.MSG_HIL_SENSOR:
                    continue
                usec = mf.HIL_SENSOR.unpack(frame.payload)[0]
                now = time.perf_counter()
                if last is not None:
                    samples.append(now - last)
                else:
                    first_usec, start = usec, now
                last = now
                sock.sendall(
                    enc.frame(
                        mf.MSG_HIL_ACTUATOR_CONTROLS,
                        mf.HIL_ACTUATOR_CONTROLS.pack(usec, flags, *controls, mode),
                    )
                )
        overall = (usec - first_usec) / 1e6 / (last - start)
        sock.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
        proc.stderr.close()
    out = _stats(samples, 0.05)
    out["overall_realtime_factor"] = overall
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20000, help="physics steps timed for the compiled kernel")
    ap.add_argument("--ticks", type=int, default=4000, help="board ticks timed in-process and over HIL")
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = ap.parse_args()
    af = load_airframe("mh850")
    kernel = bench_kernel(af, args.steps)
    baseline, diff = bench_numpy(af, max(200, args.steps // 20))
    tick = bench_board_tick(af, args.ticks)
    hil_loop = bench_hil(af, args.ticks)
    result = {
        "bare_plant_step": kernel,
        "numpy_baseline_step": baseline,
        "kernel_vs_numpy_speedup": baseline["median_us"] / kernel["median_us"],
        "kernel_numpy_max_state_difference_after_100_steps": diff,
        "board_tick_in_process": tick,
        "hil_loop_tcp": hil_loop,
        "hil_vs_in_process_ratio": hil_loop["realtime_factor"] / tick["realtime_factor"],
        "targets": {"bare_plant_realtime_factor": 1000, "hil_realtime_factor": 300},
    }
    if args.json:
        print(json.dumps(result))
        return 0
    rows = (
        ("bare plant step (compiled scalar RK4, 0.01 s)", kernel),
        ("baseline: plain numpy RK4, same equations", baseline),
        ("board tick in-process (Plant.step 0.05 s + truth + sensors)", tick),
        ("HIL lockstep loop over loopback TCP, minimal responder", hil_loop),
    )
    for name, r in rows:
        print(
            f"{name}\n    median {r['median_us']:9.2f} us   p99 {r['p99_us']:9.2f} us   "
            f"real-time factor {r['realtime_factor']:9.1f}x"
        )
    print(
        f"compiled kernel vs numpy baseline: {result['kernel_vs_numpy_speedup']:.1f}x faster "
        f"(states agree to {diff:.1e} after 100 steps)"
    )
    print(
        f"HIL overall real-time factor {hil_loop['overall_realtime_factor']:.1f}x; "
        f"HIL / in-process tick ratio {result['hil_vs_in_process_ratio']:.2f}"
    )
    print("targets: bare plant >= 1000x, HIL loop >= 300x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
