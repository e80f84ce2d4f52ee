"""One axis of the offline tube design: K (LMI), tube, tightening, DARE, terminal sets.

Inputs are discrete models in physical deviation units (SI, rad); the LMI and the terminal-set LPs
run in scaled coordinates (x~ = x / x_max, u~ = u / u_half) for conditioning.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from scipy.linalg import solve_discrete_are

from autopilot.control.artifact import AxisDesign
from autopilot.control.design import sets, terminal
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
    horizon: int,
    targets: Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
) -> tuple[AxisDesign, dict]:
    """Full design of one axis; returns the artifact part and a JSON-able summary.

    K_tube: LMI over ``vertices`` with identity weights in scaled coordinates (the tube gain is a
    robustness choice, kept apart from the tracking weights q, r). The tube S: an RPI polytope of
    e+ = (A + B K_tube) e + w (sets.rpi_polytope, template +-e_i, +-K_tube and two A_K images of
    them), whose supports bound the mRPI's from above; Z = X - S, V = U - K S. P, K_lqr: DARE with
    (q, r). ``targets(z_max, v_min, v_max)`` gives the admissible targets Theta (rows, rhs on
    [x_s; u_s]); the terminal sets (design/terminal.py) hold for every target in it.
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
    base = np.vstack([np.eye(n), -np.eye(n), k_tube, -k_tube])
    f_rows, f_rhs, policy_steps = sets.rpi_polytope(a_k, w_max, base)
    # unit rows in the QP's coordinates x / x_max: equal sets, and a QP solver meets each row to the
    # same accuracy
    norms = np.linalg.norm(f_rows * x_max[None, :], axis=1)
    f_rows, f_rhs = f_rows / norms[:, None], f_rhs / norms
    support = np.array([sets.row_max(c, f_rows, f_rhs) for c in base])
    f_sup = np.maximum(support[:n], support[n : 2 * n])
    kf_sup = np.maximum(support[2 * n : 2 * n + m], support[2 * n + m :])
    mrpi_sup = sets.support_mrpi(np.eye(n), a_k, w_max, s, alpha)
    z_min, z_max = sets.tighten_box(states, -x_max, x_max, f_sup, "state")
    v_min, v_max = sets.tighten_box(inputs, u_min, u_max, kf_sup, "input")
    stage_f = sets.support_stages(np.eye(n), a_k, w_max, horizon)
    stage_kf = sets.support_stages(k_tube, a_k, w_max, horizon)
    p, k_lqr = dare_gain(ad, bd, q, r)
    a_t = ad + bd @ k_lqr
    scale = np.concatenate([x_max, u_half])
    theta = targets(z_max, v_min, v_max)
    t_terminal = time.perf_counter()
    hf, hf_target, hf_rhs, hf_src, k_star = terminal.terminal_set(
        a_t, k_lqr, (z_min, z_max), (v_min, v_max), theta, scale
    )
    t_chisci = time.perf_counter()
    # Chisci: inside the last stage's sets X - F_N, U - K F_N, robust to A_K^N W
    c_hi, kc = x_max - stage_f[horizon], stage_kf[horizon]
    hc, hc_target, hc_rhs, _, k_chisci = terminal.terminal_set(
        a_t,
        k_lqr,
        (-c_hi, c_hi),
        (u_min + kc, u_max - kc),
        theta,
        scale,
        disturbance=(np.linalg.matrix_power(a_k, horizon), w_max),
    )
    t_end = time.perf_counter()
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
        hf_target=hf_target,
        target_rows=theta[0],
        target_rhs=theta[1],
        hf_chisci=hc,
        hf_chisci_target=hc_target,
        hf_chisci_rhs=hc_rhs,
        f_rows=f_rows,
        f_rhs=f_rhs,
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
        "mrpi_tightening_state_pct": dict(zip(states, (100 * mrpi_sup / x_max).tolist(), strict=True)),
        "tube_rows": len(f_rhs),
        "tube_policy_steps": policy_steps,
        "terminal_rows": len(hf_rhs),
        "terminal_k_star": k_star,
        "terminal_seconds": t_chisci - t_terminal,
        "chisci_terminal_rows": len(hc_rhs),
        "chisci_terminal_k_star": k_chisci,
        "chisci_terminal_seconds": t_end - t_chisci,
        "lqr_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(ad + bd @ k_lqr)))),
        "seconds": time.perf_counter() - t0,
    }
    return axis, summary
