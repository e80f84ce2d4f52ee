"""One axis of the offline tube design: K (LMI), mRPI, tightening, DARE, terminal set.

Inputs are discrete models in physical deviation units (SI, rad); the LMI and the terminal-set LPs
run in scaled coordinates (x~ = x / x_max, u~ = u / u_half) for conditioning.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.linalg import solve_discrete_are

from autopilot.control.artifact import AxisDesign
from autopilot.control.design import sets
from autopilot.control.design.lmi import robust_gain, spectral_radii


def dare_gain(ad: np.ndarray, bd: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Terminal weight P from the DARE and the LQR gain K (u = K x) for (A, B, Q, R)."""
    p = solve_discrete_are(ad, bd, q, r)
    k = -np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)
    return 0.5 * (p + p.T), k


def design_axis(
    states: tuple[str, ...],
    inputs: tuple[str, ...],
    ts_s: float,
    nominal: tuple[np.ndarray, np.ndarray],
    vertices: list[tuple[np.ndarray, np.ndarray]],
    x_max: np.ndarray,
    u_min: np.ndarray,
    u_max: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    w_max: np.ndarray,
    horizon: int = 15,
) -> tuple[AxisDesign, dict]:
    """Full design of one axis; returns the artifact part and a JSON-able summary.

    K_tube: LMI over ``vertices`` with identity weights in scaled coordinates (the tube gain is a
    robustness choice, kept apart from the tracking weights q, r). F: mRPI outer approximation of
    e+ = (A + B K_tube) e + w. Z = X - F, V = U - K F. P, K_lqr: DARE with (q, r). Terminal set: the
    maximal positively invariant set of A + B K_lqr inside Z and V.
    """
    t0 = time.perf_counter()
    ad, bd = nominal
    n, m = bd.shape
    u_half = 0.5 * (u_max - u_min)
    k_tube, lmi_solver = robust_gain(
        vertices, np.diag(1.0 / x_max**2), np.diag(1.0 / u_half**2), x_max, u_half
    )
    radii = spectral_radii(vertices, k_tube)
    if max(radii) >= 1.0:
        raise sets.DesignError(
            f"robust gain does not stabilise every vertex (max spectral radius {max(radii):.4f})"
        )
    a_k = ad + bd @ k_tube
    s, alpha = sets.mrpi_box(a_k, w_max)
    f_sup = sets.support_mrpi(np.eye(n), a_k, w_max, s, alpha)
    kf_sup = sets.support_mrpi(k_tube, a_k, w_max, s, alpha)
    z_min, z_max = sets.tighten_box(states, -x_max, x_max, f_sup, "state")
    v_min, v_max = sets.tighten_box(inputs, u_min, u_max, kf_sup, "input")
    stage_f = sets.support_stages(np.eye(n), a_k, w_max, horizon)
    stage_kf = sets.support_stages(k_tube, a_k, w_max, horizon)
    p, k_lqr = dare_gain(ad, bd, q, r)
    # Terminal-set LPs in scaled coordinates: rows H~ = H diag(x_max).
    h_c = np.vstack([np.eye(n), -np.eye(n), k_lqr, -k_lqr])
    rhs_c = np.concatenate([z_max, -z_min, v_max, -v_min])
    dx = np.diag(x_max)
    a_t_scaled = np.linalg.solve(dx, (ad + bd @ k_lqr) @ dx)
    hf_s, hf_rhs, hf_src, k_star = sets.max_invariant_set(a_t_scaled, h_c @ dx, rhs_c)
    hf = hf_s @ np.linalg.inv(dx)
    axis = AxisDesign(
        states=states,
        inputs=inputs,
        ts_s=ts_s,
        ad=ad,
        bd=bd,
        x_max=x_max,
        u_min=u_min,
        u_max=u_max,
        q=q,
        r=r,
        p=p,
        k_lqr=k_lqr,
        k_tube=k_tube,
        w_max=w_max,
        mrpi_s=s,
        mrpi_alpha=alpha,
        f_support=f_sup,
        kf_support=kf_sup,
        z_max=z_max,
        z_min=z_min,
        v_min=v_min,
        v_max=v_max,
        stage_f_support=stage_f,
        stage_kf_support=stage_kf,
        hf=hf,
        hf_rhs=hf_rhs,
        hf_source=hf_src,
        horizon=horizon,
    )
    summary = {
        "K_tube": k_tube.tolist(),
        "lmi_solver": lmi_solver,
        "spectral_radii": radii,
        "max_spectral_radius": max(radii),
        "mrpi_s": s,
        "mrpi_alpha": alpha,
        "tightening_state_pct": dict(zip(states, (100 * f_sup / x_max).tolist(), strict=True)),
        "tightening_input_pct": dict(zip(inputs, (100 * 2 * kf_sup / (u_max - u_min)).tolist(), strict=True)),
        "terminal_rows": len(hf_rhs),
        "terminal_k_star": k_star,
        "lqr_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(ad + bd @ k_lqr)))),
        "seconds": time.perf_counter() - t0,
    }
    return axis, summary
