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
from scipy.optimize import brentq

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
    #: the Dutch roll's damping ratio the PID's sideslip damper gives (sideslip_damper_gain)
    slip_zeta: float = 0.25
    #: the damper's washout time constant (s)
    slip_washout_s: float = 1.0


def roll_loop(
    a_lat: np.ndarray, b_lat: np.ndarray, kp_roll: float, kd_roll: float, kv_slip: float, washout_s: float
) -> np.ndarray:
    """The lateral model with the PID's roll loop closed, reference zero (5 x 5, states v, p, r, phi
    and the washout's low-passed v, m/s).

    aileron = -kp_roll phi - kd_roll p + kv_slip (v - v_lp), v_lp' = (v - v_lp) / washout_s: the
    washout passes the Dutch roll's sideslip and blocks a slow one (a long gust), so the damper does
    not hold a steady aileron against it.
    """
    a = np.zeros((5, 5))
    a[:4, :4] = a_lat
    a[4, 0], a[4, 4] = 1.0 / washout_s, -1.0 / washout_s
    gain = np.array([kv_slip, -kd_roll, 0.0, -kp_roll, -kv_slip])
    a[:4] += np.outer(b_lat[:, 0], gain)
    return a


def least_damping(a: np.ndarray) -> float:
    """The smallest damping ratio (-) over the eigenvalues of ``a`` (a real pole counts 1, or -1 when
    unstable)."""
    return float(min(-ev.real / abs(ev) if abs(ev) > 0.0 else 0.0 for ev in np.linalg.eigvals(a)))


def sideslip_damper_gain(
    a_lat: np.ndarray,
    b_lat: np.ndarray,
    kp_roll: float,
    kd_roll: float,
    washout_s: float,
    zeta: float,
    kv_max: float = 0.5,
) -> float:
    """The washed-out sideslip gain kv (rad aileron per m/s of v) of least magnitude that gives every
    mode of :func:`roll_loop` a damping ratio of at least ``zeta``.

    On a rudderless flying wing the roll PD loop alone leaves the Dutch roll at a damping ratio of
    about 0.1: in moderate turbulence it rang at +-100 deg/s of yaw rate, saturating the aileron, and
    lost 17 m of height (issue 10). The aileron's adverse yaw damps it through the sideslip. The least
    gain keeps gusts from filling the aileron's travel (a gain of -0.53 rad/(m/s) did).
    """

    def margin(kv: float) -> float:
        return least_damping(roll_loop(a_lat, b_lat, kp_roll, kd_roll, kv, washout_s)) - zeta

    if margin(0.0) >= 0.0:
        return 0.0
    probe = 1e-3 * kv_max
    sign = 1.0 if margin(probe) > margin(-probe) else -1.0
    if margin(sign * kv_max) < 0.0:
        raise ValueError(f"no sideslip gain up to {kv_max} rad/(m/s) damps the roll loop to zeta {zeta}")
    return float(brentq(lambda k: margin(sign * k), 0.0, kv_max, xtol=1e-9) * sign)


def course_pid_gains(
    a_cl: np.ndarray, b_cl: np.ndarray, airspeed_mps: float, omega_chi: float, zeta: float
) -> tuple[float, float]:
    """Course PI gains (kp rad/rad, ki 1/s) placed on the closed roll loop (B&M's rule, exactly).

    a_cl (n x n), b_cl (n,): the continuous lateral model (v, p, r, phi, then the roll loop's own
    states) with the roll loop closed, input the roll reference (rad). Closing
    phi_c = kp e + ki integral(e), e = chi_c - chi, with level-flight small-angle kinematics psi' = r,
    chi = psi + v / V, puts a complex pole pair at natural frequency omega_chi (rad/s) and damping
    zeta. The closed loop's characteristic polynomial is affine in (kp, ki), so the pair is
    placed by one 2x2 linear solve. Unlike kp = 2 zeta omega_chi V / g, ki = omega_chi^2 V / g, this
    accounts for the roll loop's own lag (with those a slow roll loop makes the course loop ring).
    """
    n = a_cl.shape[0]
    m = np.zeros((n + 2, n + 2))  # states v, p, r, phi, ..., psi, integral(e)
    m[:n, :n] = a_cl
    m[n, 2] = 1.0
    course = np.zeros(n + 2)
    course[0], course[n] = 1.0 / airspeed_mps, 1.0
    m[n + 1] = -course
    b = np.concatenate([b_cl, np.zeros(2)])
    s = complex(-zeta * omega_chi, omega_chi * math.sqrt(1.0 - zeta**2))
    # det(sI - m - b k^T) = det(sI - m) (1 - k^T (sI - m)^-1 b) with k = -kp course + ki e_(n+1)
    g = np.linalg.solve(s * np.eye(n + 2) - m, b)
    row = np.array([-course @ g, g[n + 1]])
    kp, ki = np.linalg.solve(np.array([row.real, row.imag]), np.array([1.0, 0.0]))
    if not (kp > 0.0 and ki > 0.0):
        raise ValueError(
            f"no positive course PI places omega {omega_chi:.3g} rad/s, zeta {zeta}: "
            "raise pid_course_separation"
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
    kv_slip = sideslip_damper_gain(a_lat, b_lat, kp_roll, kd_roll, bw.slip_washout_s, bw.slip_zeta)
    # the steady turn at phi (v, p, r, phi, aileron): its aileron is the roll loop's feed-forward
    ss = np.linalg.solve(
        np.block([[a_lat, b_lat], [np.array([[0.0, 0.0, 0.0, 1.0, 0.0]])]]),
        np.array([0.0, 0.0, 0.0, 0.0, 1.0]),
    )
    # the roll loop as pid.py closes it, sin(phi_c) ~ phi_c: phi_c enters through kp_roll and the
    # feed-forward; the washout leaves the damper out of the steady state
    roll_input = np.concatenate([(ss[4] + kp_roll) * b_lat[:, 0], [0.0]])
    # the course pair sits below the roll PD loop's slowest pole (the washout's own slow real pole
    # is no lag of the roll response: it only fades the damper)
    roll_pd = roll_loop(a_lat, b_lat, kp_roll, kd_roll, 0.0, bw.slip_washout_s)[:4, :4]
    omega_chi = float(np.min(np.abs(np.linalg.eigvals(roll_pd)))) / bw.pid_course_separation
    kp_course_pid, ki_course_pid = course_pid_gains(
        roll_loop(a_lat, b_lat, kp_roll, kd_roll, kv_slip, bw.slip_washout_s),
        roll_input,
        airspeed_mps,
        omega_chi,
        z,
    )
    return PidGains(
        kv_slip=kv_slip,
        slip_washout_s=bw.slip_washout_s,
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
