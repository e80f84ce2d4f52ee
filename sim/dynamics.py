"""The 6-DOF rigid-body plant (Beard & McLain ch. 3-4) as compiled scalar kernels.

State vector ``x`` (13 elements, float64):
    0..2   p_n, p_e, p_d    position in NED relative to home (m); home is on the ground, so h = -p_d
    3..5   u, v, w          inertial (ground-relative) velocity in body FRD axes (m/s)
    6..9   e0, e1, e2, e3   unit quaternion of body FRD w.r.t. NED (scalar first)
    10..12 p, q, r          body angular rates (rad/s)

Controls are elevon surfaces, already limited: ``delta_e = (R + L)/2``, ``delta_a = (R - L)/2`` (rad,
positive trailing edge down) and throttle 0..1. ``alt_ref`` is the AMSL altitude (m) of p_d = 0; it
picks the ISA density. Wind: steady NED wind (m/s) plus a gust already in body axes (m/s).

Everything is written as scalar arithmetic under numba so one 0.01 s RK4 step costs microseconds; the
kernels allocate nothing per step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.constants import g as GRAVITY

from sim.airframe import (
    DRAG_POLAR,
    P_ALPHA0,
    P_B,
    P_C,
    P_CD0,
    P_CDA,
    P_CDDE,
    P_CDP,
    P_CDQ,
    P_CL0,
    P_CLA,
    P_CLDE,
    P_CLL0,
    P_CLLB,
    P_CLLDA,
    P_CLLP,
    P_CLLR,
    P_CLQ,
    P_CM0,
    P_CMA,
    P_CMDE,
    P_CMQ,
    P_CN0,
    P_CNB,
    P_CNDA,
    P_CNP,
    P_CNR,
    P_CPROP,
    P_CQ0,
    P_CQ1,
    P_CQ2,
    P_CT0,
    P_CT1,
    P_CT2,
    P_CY0,
    P_CYB,
    P_CYDA,
    P_CYP,
    P_CYR,
    P_DPROP,
    P_DRAG,
    P_E,
    P_I0,
    P_JX,
    P_JXZ,
    P_JY,
    P_JZ,
    P_KMOTOR,
    P_KOMEGA,
    P_KQ,
    P_KTP,
    P_M_BLEND,
    P_MASS,
    P_PROP,
    P_RMOT,
    P_S,
    P_SPROP,
    P_SURF_LIM,
    P_SURF_RATE,
    P_VMAX,
    PROP_KMOTOR,
)
from sim.atmosphere import isa_density
from sim.ground import (
    CAUSE_NONE,
    CAUSE_SINK,
    CAUSE_SPEED,
    CAUSE_STEEP,
    G_C,
    G_CLEAR,
    G_K,
    G_MU,
    G_ON,
    G_PITCH_MIN,
    G_POINTS,
    G_ROLL_MAX,
    G_SINK_MAX,
    G_SLIP,
    G_SPEED_MAX,
    N_CONTACT,
    N_POINTS,
    NO_GROUND,
)

N_STATE = 13
MIN_AIRSPEED = 0.5  # below this the non-dimensional rate terms (b/2Va) are meaningless
# aux outputs of forces(): airspeed, alpha, beta, specific force (body, m/s^2), thrust (N), rho
N_AUX = 8
# Dryden gust generator state: u (1st order), v (2 states), w (2 states)
N_GUST_STATE = 5


@njit(cache=True)
def rotation_body_to_ned(x):
    """The body -> NED rotation matrix of state ``x`` (quaternion x[6:10]), row by row."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    return (
        e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3,
        2.0 * (e1 * e2 - e3 * e0),
        2.0 * (e1 * e3 + e2 * e0),
        2.0 * (e1 * e2 + e3 * e0),
        e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3,
        2.0 * (e2 * e3 - e1 * e0),
        2.0 * (e1 * e3 - e2 * e0),
        2.0 * (e2 * e3 + e1 * e0),
        e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2,
    )


@njit(cache=True)
def forces(x, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, out, aux):
    """Total body force (N) and moment (N m) into ``out[0:6]`` = (fx, fy, fz, l, m, n).

    ``aux`` receives (Va, alpha, beta, sfx, sfy, sfz, thrust, rho): the specific force (what an
    accelerometer reads) is the aerodynamic plus propulsive force over mass.
    """
    # body -> NED rotation; only its transpose is needed to carry the NED wind into body axes
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = rotation_body_to_ned(x)
    ur = x[3] - (r11 * wn + r21 * we + r31 * wd) - gu
    vr = x[4] - (r12 * wn + r22 * we + r32 * wd) - gv
    wr = x[5] - (r13 * wn + r23 * we + r33 * wd) - gw
    va = math.sqrt(ur * ur + vr * vr + wr * wr)
    alpha = math.atan2(wr, ur)
    beta = math.asin(max(-1.0, min(1.0, vr / va))) if va > 1e-9 else 0.0
    vd = max(va, MIN_AIRSPEED)
    rho = isa_density(alt_ref - x[2])
    qbar = 0.5 * rho * va * va
    mass = prm[P_MASS]
    s, b, c = prm[P_S], prm[P_B], prm[P_C]
    p, q, r = x[10], x[11], x[12]

    # stall blend between the linear lift curve and flat-plate lift; exponents clamped against overflow
    m_bl, a0 = prm[P_M_BLEND], prm[P_ALPHA0]
    ex1 = math.exp(max(-50.0, min(50.0, -m_bl * (alpha - a0))))
    ex2 = math.exp(max(-50.0, min(50.0, m_bl * (alpha + a0))))
    sigma = (1.0 + ex1 + ex2) / ((1.0 + ex1) * (1.0 + ex2))
    cl_lin = prm[P_CL0] + prm[P_CLA] * alpha
    sa, ca = math.sin(alpha), math.cos(alpha)
    sgn = 1.0 if alpha >= 0.0 else -1.0
    cl = (1.0 - sigma) * cl_lin + sigma * 2.0 * sgn * sa * sa * ca
    if prm[P_DRAG] == DRAG_POLAR:
        ar = b * b / s
        cd = prm[P_CDP] + cl_lin * cl_lin / (math.pi * prm[P_E] * ar)
    else:
        cd = prm[P_CD0] + prm[P_CDA] * alpha
    # |delta_e| drag: a signed term would make up-elevon produce thrust
    lift = qbar * s * (cl + prm[P_CLQ] * c * q / (2.0 * vd) + prm[P_CLDE] * de)
    drag = qbar * s * (cd + prm[P_CDQ] * c * q / (2.0 * vd) + prm[P_CDDE] * abs(de))
    fax = -ca * drag + sa * lift
    faz = -sa * drag - ca * lift
    fay = (
        qbar
        * s
        * (
            prm[P_CY0]
            + prm[P_CYB] * beta
            + prm[P_CYP] * b * p / (2.0 * vd)
            + prm[P_CYR] * b * r / (2.0 * vd)
            + prm[P_CYDA] * da
        )
    )

    if prm[P_PROP] == PROP_KMOTOR:
        km = prm[P_KMOTOR] * dt
        thrust = 0.5 * rho * prm[P_SPROP] * prm[P_CPROP] * (km * km - va * va)
        ko = prm[P_KOMEGA] * dt
        torque = -prm[P_KTP] * ko * ko
    else:
        d = prm[P_DPROP]
        kq = prm[P_KQ]
        v_in = prm[P_VMAX] * dt
        qa = rho * d**5 * prm[P_CQ0] / (4.0 * math.pi * math.pi)
        qb = rho * d**4 * prm[P_CQ1] * va / (2.0 * math.pi) + kq * kq / prm[P_RMOT]
        qc = rho * d**3 * prm[P_CQ2] * va * va - kq * v_in / prm[P_RMOT] + kq * prm[P_I0]
        disc = qb * qb - 4.0 * qa * qc
        omega = (-qb + math.sqrt(disc)) / (2.0 * qa) if disc > 0.0 else 0.0
        omega = max(omega, 0.0)
        n = omega / (2.0 * math.pi)
        if omega > 1e-6:
            j = 2.0 * math.pi * va / (omega * d)
            ct = prm[P_CT2] * j * j + prm[P_CT1] * j + prm[P_CT0]
            cq = prm[P_CQ2] * j * j + prm[P_CQ1] * j + prm[P_CQ0]
        else:
            ct = 0.0
            cq = 0.0
        thrust = rho * n * n * d**4 * ct
        # the prop spins about +x (clockwise seen from behind); its reaction torque on the airframe is -x
        torque = -rho * n * n * d**5 * cq

    gx = GRAVITY * r31
    gy = GRAVITY * r32
    gz = GRAVITY * r33
    out[0] = mass * gx + fax + thrust
    out[1] = mass * gy + fay
    out[2] = mass * gz + faz
    out[3] = (
        qbar
        * s
        * b
        * (
            prm[P_CLL0]
            + prm[P_CLLB] * beta
            + prm[P_CLLP] * b * p / (2.0 * vd)
            + prm[P_CLLR] * b * r / (2.0 * vd)
            + prm[P_CLLDA] * da
        )
        + torque
    )
    out[4] = (
        qbar * s * c * (prm[P_CM0] + prm[P_CMA] * alpha + prm[P_CMQ] * c * q / (2.0 * vd) + prm[P_CMDE] * de)
    )
    out[5] = (
        qbar
        * s
        * b
        * (
            prm[P_CN0]
            + prm[P_CNB] * beta
            + prm[P_CNP] * b * p / (2.0 * vd)
            + prm[P_CNR] * b * r / (2.0 * vd)
            + prm[P_CNDA] * da
        )
    )
    aux[0] = va
    aux[1] = alpha
    aux[2] = beta
    aux[3] = (fax + thrust) / mass
    aux[4] = fay / mass
    aux[5] = faz / mass
    aux[6] = thrust
    aux[7] = rho


@njit(cache=True)
def contact_forces(x, gnd, mass, fm, aux):
    """Add the ground's force on the belly points (sim.ground: spring-damper normal force, regularised
    Coulomb friction) to ``fm`` (body N, N m) and its specific force to ``aux[3:6]``; returns the
    deepest point's depth below the ground (m, negative when all are clear). ``gnd``: the ground
    vector (G_*); without a ground (``gnd[G_ON] == 0``) nothing is added."""
    if gnd[G_ON] == 0.0:
        return -1.0e9
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = rotation_body_to_ned(x)
    u, v, w = x[3], x[4], x[5]
    p, q, r = x[10], x[11], x[12]
    k, c, mu, slip = gnd[G_K], gnd[G_C], gnd[G_MU], gnd[G_SLIP]
    deepest = -1.0e9
    for i in range(N_POINTS):
        rx, ry, rz = gnd[G_POINTS + 3 * i], gnd[G_POINTS + 3 * i + 1], gnd[G_POINTS + 3 * i + 2]
        depth = x[2] + r31 * rx + r32 * ry + r33 * rz
        deepest = max(deepest, depth)
        if depth <= 0.0:
            continue
        # the point's inertial velocity: v + omega x r, in body axes, then NED
        bx = u + q * rz - r * ry
        by = v + r * rx - p * rz
        bz = w + p * ry - q * rx
        vn = r11 * bx + r12 * by + r13 * bz
        ve = r21 * bx + r22 * by + r23 * bz
        vd = r31 * bx + r32 * by + r33 * bz
        normal = k * depth + c * vd
        if normal <= 0.0:
            continue  # the ground pushes, it never pulls
        slide = math.sqrt(vn * vn + ve * ve)
        scale = mu * normal / max(slide, slip)
        fn, fe, fd = -scale * vn, -scale * ve, -normal
        fbx = r11 * fn + r21 * fe + r31 * fd
        fby = r12 * fn + r22 * fe + r32 * fd
        fbz = r13 * fn + r23 * fe + r33 * fd
        fm[0] += fbx
        fm[1] += fby
        fm[2] += fbz
        fm[3] += ry * fbz - rz * fby
        fm[4] += rz * fbx - rx * fbz
        fm[5] += rx * fby - ry * fbx
        aux[3] += fbx / mass
        aux[4] += fby / mass
        aux[5] += fbz / mass
    return deepest


@njit(cache=True)
def derivatives(x, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, xdot, fm, aux, gnd):
    """State derivative of the 13-element state into ``xdot`` (``fm``, ``aux``: scratch, see forces;
    ``gnd``: the ground vector, :data:`sim.ground.NO_GROUND` for none)."""
    forces(x, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, fm, aux)
    contact_forces(x, gnd, prm[P_MASS], fm, aux)
    u, v, w = x[3], x[4], x[5]
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    mass = prm[P_MASS]
    jx, jy, jz, jxz = prm[P_JX], prm[P_JY], prm[P_JZ], prm[P_JXZ]
    gam = jx * jz - jxz * jxz
    g1 = jxz * (jx - jy + jz) / gam
    g2 = (jz * (jz - jy) + jxz * jxz) / gam
    g3 = jz / gam
    g4 = jxz / gam
    g5 = (jz - jx) / jy
    g6 = jxz / jy
    g7 = ((jx - jy) * jx + jxz * jxz) / gam
    g8 = jx / gam
    xdot[0] = (
        (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * u
        + 2.0 * (e1 * e2 - e3 * e0) * v
        + 2.0 * (e1 * e3 + e2 * e0) * w
    )
    xdot[1] = (
        2.0 * (e1 * e2 + e3 * e0) * u
        + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * v
        + 2.0 * (e2 * e3 - e1 * e0) * w
    )
    xdot[2] = (
        2.0 * (e1 * e3 - e2 * e0) * u
        + 2.0 * (e2 * e3 + e1 * e0) * v
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * w
    )
    xdot[3] = r * v - q * w + fm[0] / mass
    xdot[4] = p * w - r * u + fm[1] / mass
    xdot[5] = q * u - p * v + fm[2] / mass
    xdot[6] = 0.5 * (-p * e1 - q * e2 - r * e3)
    xdot[7] = 0.5 * (p * e0 + r * e2 - q * e3)
    xdot[8] = 0.5 * (q * e0 - r * e1 + p * e3)
    xdot[9] = 0.5 * (r * e0 + q * e1 - p * e2)
    l_, m_, n_ = fm[3], fm[4], fm[5]
    xdot[10] = g1 * p * q - g2 * q * r + g3 * l_ + g4 * n_
    xdot[11] = g5 * p * r - g6 * (p * p - r * r) + m_ / jy
    xdot[12] = g7 * p * q - g1 * q * r + g4 * l_ + g8 * n_


@njit(cache=True)
def rk4_step(x, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, h, k1, k2, k3, k4, tmp, fm, aux, gnd):
    """One classical RK4 step of length ``h`` (s), in place on ``x``; the quaternion is renormalised."""
    derivatives(x, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, k1, fm, aux, gnd)
    for i in range(N_STATE):
        tmp[i] = x[i] + 0.5 * h * k1[i]
    derivatives(tmp, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, k2, fm, aux, gnd)
    for i in range(N_STATE):
        tmp[i] = x[i] + 0.5 * h * k2[i]
    derivatives(tmp, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, k3, fm, aux, gnd)
    for i in range(N_STATE):
        tmp[i] = x[i] + h * k3[i]
    derivatives(tmp, de, da, dt, prm, alt_ref, wn, we, wd, gu, gv, gw, k4, fm, aux, gnd)
    for i in range(N_STATE):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    norm = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    for i in range(6, 10):
        x[i] /= norm


@njit(cache=True)
def dryden_scales(h_agl_m, w20_mps):
    """MIL-F-8785C low-altitude Dryden scales at ``h_agl_m``: (sigma_u=sigma_v, sigma_w, L_u=L_v, L_w).

    Below 10 ft and above 1000 ft the altitude is clamped (the low-altitude model's range).
    """
    h_ft = min(max(h_agl_m / 0.3048, 10.0), 1000.0)
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20_mps
    sigma_u = sigma_w / base**0.4
    l_u = h_ft / base**1.2 * 0.3048
    l_w = h_ft * 0.3048
    return sigma_u, sigma_w, l_u, l_w


@njit(cache=True)
def dryden_step(g, va, h_agl_m, w20_mps, ts, n0, n1, n2):
    """Advance the Dryden filters (state ``g``, 5 elements) by ``ts`` with standard normals n0..n2.

    The filters H_u = sigma_u sqrt(2V/(pi L_u)) / (s + V/L_u) and H_v,w = sigma sqrt(3V/(pi L))
    (s + V/(sqrt(3) L)) / (s + V/L)^2 are discretised exactly (zero-order hold) and driven by white noise
    of two-sided PSD pi, i.e. a held sample of variance pi/ts: that is the drive under which the output
    RMS equals sigma. V is the current speed through the mean air mass, so the coefficients are
    refreshed every step.
    """
    sigma_u, sigma_w, l_u, l_w = dryden_scales(h_agl_m, w20_mps)
    v = max(va, MIN_AIRSPEED)
    drive = math.sqrt(math.pi / ts)
    eps = v / l_u
    a = math.exp(-eps * ts)
    g[0] = a * g[0] + (1.0 - a) / eps * sigma_u * math.sqrt(2.0 * v / (math.pi * l_u)) * drive * n0
    for k in range(2):
        lk = l_u if k == 0 else l_w
        nk = n1 if k == 0 else n2
        eps = v / lk
        ex = math.exp(-eps * ts)
        x1, x2 = g[1 + 2 * k], g[2 + 2 * k]
        inp = drive * nk
        gain1 = (1.0 - ex * (1.0 + eps * ts)) / (eps * eps)
        g[1 + 2 * k] = ex * ((1.0 + eps * ts) * x1 + ts * x2) + gain1 * inp
        g[2 + 2 * k] = ex * (-eps * eps * ts * x1 + (1.0 - eps * ts) * x2) + ts * ex * inp


@njit(cache=True)
def dryden_output(g, va, h_agl_m, w20_mps, out):
    """Body-axis gust (m/s) from the filter state ``g`` into ``out[0:3]`` = (u_g, v_g, w_g)."""
    sigma_u, sigma_w, l_u, l_w = dryden_scales(h_agl_m, w20_mps)
    v = max(va, MIN_AIRSPEED)
    out[0] = g[0]
    eps = v / l_u
    out[1] = sigma_u * math.sqrt(3.0 * v / (math.pi * l_u)) * (eps / math.sqrt(3.0) * g[1] + g[2])
    eps = v / l_w
    out[2] = sigma_w * math.sqrt(3.0 * v / (math.pi * l_w)) * (eps / math.sqrt(3.0) * g[3] + g[4])


@njit(cache=True)
def integrate(x, surf, cmd, prm, alt_ref, wind, w20_mps, gust_state, gust, noise, n_steps, h, aux):
    """:func:`integrate_ground` without a ground model: the aircraft's first contact with p_d = 0 ends
    the integration."""
    contact = np.zeros(N_CONTACT)
    return integrate_ground(
        x,
        surf,
        cmd,
        prm,
        alt_ref,
        wind,
        w20_mps,
        gust_state,
        gust,
        noise,
        n_steps,
        h,
        aux,
        NO_GROUND,
        contact,
    )


@njit(cache=True)
def integrate_ground(
    x, surf, cmd, prm, alt_ref, wind, w20_mps, gust_state, gust, noise, n_steps, h, aux, gnd, contact
):
    """Advance the plant ``n_steps`` RK4 steps of ``h`` seconds, in place.

    x: state (13); surf: actual (right elevon rad, left elevon rad, throttle) after limits, updated;
    cmd: the commanded (right, left, throttle), clipped here to +-surface limit and 0..1, surfaces
    slewed at no more than the rate limit; wind: steady NED wind (3, m/s); w20_mps: wind speed at 20 ft
    for Dryden turbulence (0 = off); gust_state (5) and gust (3, body m/s): the turbulence filter,
    updated; noise: (n_steps, 3) standard normals driving it; aux: forces() aux at the final state.
    gnd: the ground vector (sim.ground; NO_GROUND: none); contact (N_CONTACT): [0] 1 while a belly
    point touches (updated), [1] set to the CAUSE_* of a crash.
    Returns the number of steps completed: fewer than ``n_steps`` when the aircraft crashed in the
    next step (its centre of gravity reached the ground, p_d >= 0; or, with a ground, a touchdown
    beyond the ground's limits) or the state stopped being finite; ``x`` is then the last good state
    (still finite and above the ground), for the caller to record and put down.
    """
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    fm = np.empty(6)
    lim = prm[P_SURF_LIM]
    slew = prm[P_SURF_RATE] * h
    c_r = min(max(cmd[0], -lim), lim)
    c_l = min(max(cmd[1], -lim), lim)
    surf[2] = min(max(cmd[2], 0.0), 1.0)
    prev = np.empty(N_STATE)
    done = n_steps
    for k in range(n_steps):
        prev[:] = x
        surf[0] += min(max(c_r - surf[0], -slew), slew)
        surf[1] += min(max(c_l - surf[1], -slew), slew)
        de = 0.5 * (surf[0] + surf[1])
        da = 0.5 * (surf[0] - surf[1])
        v_mean = 0.0
        if w20_mps > 0.0:
            # the filters take the speed through the mean (steady) air mass: feeding them the gusty
            # airspeed closes a loop gust -> airspeed -> filter gain -> gust that can run away
            forces(x, de, da, surf[2], prm, alt_ref, wind[0], wind[1], wind[2], 0.0, 0.0, 0.0, fm, aux)
            v_mean = aux[0]
            dryden_output(gust_state, v_mean, -x[2], w20_mps, gust)
        rk4_step(
            x,
            de,
            da,
            surf[2],
            prm,
            alt_ref,
            wind[0],
            wind[1],
            wind[2],
            gust[0],
            gust[1],
            gust[2],
            h,
            k1,
            k2,
            k3,
            k4,
            tmp,
            fm,
            aux,
            gnd,
        )
        finite = True
        for i in range(N_STATE):
            if not math.isfinite(x[i]):
                finite = False
        if not finite or x[2] >= 0.0:
            x[:] = prev
            done = k
            break
        if gnd[G_ON] != 0.0:
            cause = touchdown(prev, x, gnd, contact)
            if cause != CAUSE_NONE:
                contact[1] = cause
                x[:] = prev
                done = k
                break
        if w20_mps > 0.0:
            dryden_step(gust_state, v_mean, -x[2], w20_mps, h, noise[k, 0], noise[k, 1], noise[k, 2])
    de = 0.5 * (surf[0] + surf[1])
    da = 0.5 * (surf[0] - surf[1])
    forces(x, de, da, surf[2], prm, alt_ref, wind[0], wind[1], wind[2], gust[0], gust[1], gust[2], fm, aux)
    contact_forces(x, gnd, prm[P_MASS], fm, aux)
    return done


@njit(cache=True)
def deepest_depth(x, gnd):
    """Depth (m) of the lowest belly point below the ground (negative: all clear)."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    r31 = 2.0 * (e1 * e3 - e2 * e0)
    r32 = 2.0 * (e2 * e3 + e1 * e0)
    r33 = e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2
    deepest = -1.0e9
    for i in range(N_POINTS):
        j = G_POINTS + 3 * i
        deepest = max(deepest, x[2] + r31 * gnd[j] + r32 * gnd[j + 1] + r33 * gnd[j + 2])
    return deepest


@njit(cache=True)
def touchdown(prev, x, gnd, contact):
    """Track belly contact from ``prev`` to ``x`` (updating ``contact[0]``) and judge a touchdown (the
    first contact after the belly was clear) by the state before it: CAUSE_NONE for a landing (or no
    touchdown), else why it is a crash."""
    deepest = deepest_depth(x, gnd)
    if contact[0] == 0.0:
        if deepest <= 0.0:
            return CAUSE_NONE
        contact[0] = 1.0
        e0, e1, e2, e3 = prev[6], prev[7], prev[8], prev[9]
        vn, ve, vd = body_to_ned(e0, e1, e2, e3, prev[3], prev[4], prev[5])
        phi, theta, _ = quat_to_euler(e0, e1, e2, e3)
        if math.sqrt(vn * vn + ve * ve) > gnd[G_SPEED_MAX]:
            return CAUSE_SPEED
        if vd > gnd[G_SINK_MAX]:
            return CAUSE_SINK
        if theta < gnd[G_PITCH_MIN] or abs(phi) > gnd[G_ROLL_MAX]:
            return CAUSE_STEEP
        contact[2] = 1.0
        contact[3] = vd
        contact[4] = math.sqrt(vn * vn + ve * ve)
        contact[5] = theta
        contact[6] = phi
        return CAUSE_NONE
    if deepest < -gnd[G_CLEAR]:
        contact[0] = 0.0
    return CAUSE_NONE


@njit(cache=True)
def euler_to_quat(phi, theta, psi, out):
    """Quaternion (e0..e3) of 3-2-1 Euler angles (rad) into ``out[0:4]``."""
    cp, sp = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cs, ss = math.cos(0.5 * psi), math.sin(0.5 * psi)
    out[0] = cs * ct * cp + ss * st * sp
    out[1] = cs * ct * sp - ss * st * cp
    out[2] = cs * st * cp + ss * ct * sp
    out[3] = ss * ct * cp - cs * st * sp


@njit(cache=True)
def quat_to_euler(e0, e1, e2, e3):
    """3-2-1 Euler angles (phi, theta, psi) in rad of a unit quaternion; psi in (-pi, pi]."""
    phi = math.atan2(2.0 * (e0 * e1 + e2 * e3), e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2)
    theta = math.asin(max(-1.0, min(1.0, 2.0 * (e0 * e2 - e1 * e3))))
    psi = math.atan2(2.0 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)
    return phi, theta, psi


def state_derivative(
    prm: np.ndarray,
    x: np.ndarray,
    elevator: float,
    aileron: float,
    throttle: float,
    alt_ref: float,
    wind_ned=(0.0, 0.0, 0.0),
    gust_body=(0.0, 0.0, 0.0),
):
    """Convenience wrapper for offline use (trim, linearisation): returns (xdot (13,), aux (8,))."""
    xdot = np.empty(N_STATE)
    fm = np.empty(6)
    aux = np.empty(N_AUX)
    derivatives(
        np.asarray(x, dtype=float),
        elevator,
        aileron,
        throttle,
        prm,
        alt_ref,
        float(wind_ned[0]),
        float(wind_ned[1]),
        float(wind_ned[2]),
        float(gust_body[0]),
        float(gust_body[1]),
        float(gust_body[2]),
        xdot,
        fm,
        aux,
        NO_GROUND,
    )
    return xdot, aux


@njit(cache=True)
def body_to_ned(e0, e1, e2, e3, x, y, z):
    """Rotate a body-FRD vector into NED with the unit quaternion (e0..e3)."""
    return (
        (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * x
        + 2.0 * (e1 * e2 - e3 * e0) * y
        + 2.0 * (e1 * e3 + e2 * e0) * z,
        2.0 * (e1 * e2 + e3 * e0) * x
        + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * y
        + 2.0 * (e2 * e3 - e1 * e0) * z,
        2.0 * (e1 * e3 - e2 * e0) * x
        + 2.0 * (e2 * e3 + e1 * e0) * y
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * z,
    )


@njit(cache=True)
def ned_to_body(e0, e1, e2, e3, n, e, d):
    """Rotate a NED vector into body FRD (the transpose of :func:`body_to_ned`)."""
    return body_to_ned(e0, -e1, -e2, -e3, n, e, d)
