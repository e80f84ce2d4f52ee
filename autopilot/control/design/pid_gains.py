"""Successive-loop-closure gains (Beard & McLain ch. 6) from the continuous linear models.

Transfer-function coefficients are read off the continuous Jacobians in the project's state order,
lon (u, alpha, theta, q, h | throttle, elevator), lat (v, p, r, phi | aileron):
a_phi1 = -A_lat[p, p], a_phi2 = B_lat[p, aileron]; a_theta1 = -A_lon[q, q], a_theta2 = -A_lon[q, alpha],
a_theta3 = B_lon[q, elevator]; a_V1 = -A_lon[u, u], a_V2 = B_lon[u, throttle].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.constants import g as GRAVITY_MPS2
from scipy.optimize import minimize

from autopilot.control.artifact import PidGains


@dataclass(frozen=True)
class LoopBandwidths:
    """Design choices (rad/s, dimensionless): inner loop natural frequencies and separations, damping.

    The course loop sits course_separation (B&M's W_chi, 5..20) below the roll loop:
    omega_course = omega_roll / course_separation (rad/s). That holds for the LQR/TRMPC's fast closed
    roll loop; the PID's own closed roll loop is slower, so its course PI sits pid_course_separation
    below that loop's slowest closed-loop pole (course_pid_gains).
    """

    omega_roll: float = 12.0
    course_separation: float = 12.0
    omega_pitch: float = 25.0
    altitude_separation: float = 30.0
    omega_speed: float = 2.0
    zeta: float = 0.707
    pid_course_separation: float = 7.0


def lateral_augmentation(
    a_lat: np.ndarray, b_lat: np.ndarray, kp_roll: float, kd_roll: float, gain_penalty: float = 0.01
) -> tuple[float, float]:
    """Sideslip and yaw-rate gains (kv rad/(m/s), kr rad/(rad/s)) that stabilise the roll PD loop.

    With aileron = -kp phi - kd p + kv v + kr r on the continuous lateral model, choose (kv, kr) to
    minimise the spectral abscissa plus gain_penalty (kv^2 + kr^2) (Nelder-Mead from zero). On a
    rudderless flying wing the roll PD loop alone leaves the Dutch roll barely damped; on a
    weathercock-neutral one it has an unstable real pole.
    """

    def cost(k):
        gain = np.array([[k[0], -kd_roll, k[1], -kp_roll]])
        return float(np.max(np.linalg.eigvals(a_lat + b_lat @ gain).real)) + gain_penalty * float(k @ k)

    res = minimize(
        cost, np.zeros(2), method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 4000}
    )
    if cost(res.x) - gain_penalty * float(res.x @ res.x) >= 0.0:
        raise ValueError("no sideslip/yaw-rate augmentation stabilises the roll loop")
    return float(res.x[0]), float(res.x[1])


def course_pid_gains(
    a_cl: np.ndarray, b_cl: np.ndarray, airspeed_mps: float, separation: float, zeta: float
) -> tuple[float, float]:
    """Course PI gains (kp rad/rad, ki 1/s) placed on the closed roll loop (B&M's rule, exactly).

    a_cl (4x4), b_cl (4,): the continuous lateral model (v, p, r, phi) with the roll loop closed, input
    the roll reference (rad). Closing phi_c = kp e + ki integral(e), e = chi_c - chi, with level-flight
    small-angle kinematics psi' = r, chi = psi + v / V, puts a complex pole pair at natural frequency
    omega_chi = omega_phi / separation (rad/s), omega_phi the slowest closed roll pole's magnitude,
    and damping zeta. The closed loop's characteristic polynomial is affine in (kp, ki), so the pair is
    placed by one 2x2 linear solve. Unlike kp = 2 zeta omega_chi V / g, ki = omega_chi^2 V / g, this
    accounts for the roll loop's own lag (with those a slow roll loop makes the course loop ring).
    """
    omega_chi = float(np.min(np.abs(np.linalg.eigvals(a_cl)))) / separation
    m = np.zeros((6, 6))  # states v, p, r, phi, psi, integral(e)
    m[:4, :4] = a_cl
    m[4, 2] = 1.0
    course = np.array([1.0 / airspeed_mps, 0.0, 0.0, 0.0, 1.0, 0.0])
    m[5] = -course
    b = np.concatenate([b_cl, np.zeros(2)])
    s = complex(-zeta * omega_chi, omega_chi * math.sqrt(1.0 - zeta**2))
    # det(sI - m - b k^T) = det(sI - m) (1 - k^T (sI - m)^-1 b) with k = -kp course + ki e_5
    g = np.linalg.solve(s * np.eye(6) - m, b)
    row = np.array([-course @ g, g[5]])
    kp, ki = np.linalg.solve(np.array([row.real, row.imag]), np.array([1.0, 0.0]))
    if not (kp > 0.0 and ki > 0.0):
        raise ValueError(
            f"no positive course PI places omega {omega_chi:.3g} rad/s, zeta {zeta}: "
            f"raise pid_course_separation ({separation})"
        )
    return float(kp), float(ki)


def pid_gains(
    a_lon: np.ndarray,
    b_lon: np.ndarray,
    a_lat: np.ndarray,
    b_lat: np.ndarray,
    airspeed_mps: float,
    bw: LoopBandwidths = LoopBandwidths(),
) -> PidGains:
    """Gains for the PID baseline from continuous (A, B) in the project's state order (SI, rad)."""
    a_phi1, a_phi2 = -a_lat[1, 1], b_lat[1, 0]
    a_th1, a_th2, a_th3 = -a_lon[3, 3], -a_lon[3, 1], b_lon[3, 1]
    a_v1, a_v2 = -a_lon[0, 0], b_lon[0, 0]
    z = bw.zeta
    kp_roll = bw.omega_roll**2 / a_phi2
    kd_roll = (2 * z * bw.omega_roll - a_phi1) / a_phi2
    w_chi = bw.omega_roll / bw.course_separation
    kp_course = 2 * z * w_chi * airspeed_mps / GRAVITY_MPS2
    ki_course = w_chi**2 * airspeed_mps / GRAVITY_MPS2
    kp_pitch = (bw.omega_pitch**2 - a_th2) / a_th3
    kd_pitch = (2 * z * bw.omega_pitch - a_th1) / a_th3
    k_dc = kp_pitch * a_th3 / (a_th2 + kp_pitch * a_th3)
    if not math.isfinite(k_dc) or k_dc <= 0.05:
        raise ValueError(f"pitch loop DC gain {k_dc:.3g} too small: raise omega_pitch ({bw.omega_pitch})")
    w_h = bw.omega_pitch / bw.altitude_separation
    kp_alt = 2 * z * w_h / (k_dc * airspeed_mps)
    ki_alt = w_h**2 / (k_dc * airspeed_mps)
    kp_speed = (2 * z * bw.omega_speed - a_v1) / a_v2
    ki_speed = bw.omega_speed**2 / a_v2
    kv_slip, kr_yaw = lateral_augmentation(a_lat, b_lat, kp_roll, kd_roll)
    ss = np.linalg.solve(
        np.block([[a_lat, b_lat], [np.array([[0.0, 0.0, 0.0, 1.0, 0.0]])]]),
        np.array([0.0, 0.0, 0.0, 0.0, 1.0]),
    )
    # the roll loop as pid.py closes it, sin(phi_c) ~ phi_c: phi_c enters through kp_roll and the
    # steady-turn feed-forward
    gain = np.array([[kv_slip, -kd_roll, kr_yaw, -kp_roll]])
    roll_input = (ss[4] + kp_roll - kv_slip * ss[0] - kr_yaw * ss[2]) * b_lat[:, 0]
    kp_course_pid, ki_course_pid = course_pid_gains(
        a_lat + b_lat @ gain, roll_input, airspeed_mps, bw.pid_course_separation, z
    )
    return PidGains(
        kv_slip=kv_slip,
        kr_yaw=kr_yaw,
        v_per_roll=float(ss[0]),
        r_per_roll=float(ss[2]),
        aileron_per_roll=float(ss[4]),
        kp_course=float(kp_course),
        ki_course=float(ki_course),
        kp_course_pid=kp_course_pid,
        ki_course_pid=ki_course_pid,
        kp_roll=float(kp_roll),
        kd_roll=float(kd_roll),
        kp_pitch=float(kp_pitch),
        kd_pitch=float(kd_pitch),
        kp_alt=float(kp_alt),
        ki_alt=float(ki_alt),
        kp_speed=float(kp_speed),
        ki_speed=float(ki_speed),
    )
