"""Terminal sets valid for every admissible target (Limon et al. 2008) and Chisci's robust one.

The target (x_s, u_s) changes at every solve (reference and offset-free disturbance estimate,
``tracking.py``), so the terminal set lives in the augmented space (e, theta), e = z_N - x_s and
theta = [x_s; u_s] the target itself, with e+ = A_t e (A_t = A + B K_lqr, the terminal law
u = u_s + K_lqr e) and theta+ = theta. theta is the full target vector, not a low-dimensional
parameter such as (phi, sin phi): the offset-free target calculation solves
[[A - I, B], [C, 0]] [x_s; u_s] = [-d; r] with a disturbance estimate d of the state's dimension,
so the targets fill an (n + m)-dimensional set and any smaller family would miss some. Theta is an
outer polytope of the targets the tracking can produce (:func:`lon_targets`, :func:`lat_targets`:
a box strictly inside Z x V and the steady-state relation under the estimate's bound), which makes the
maximal invariant set finitely determined (every constraint keeps a margin at e = 0 that
A_t^k e, k -> inf, cannot use up), so no lambda-contraction is needed.

A set is stored as rows acting on dz = z_N - x_s and on the target: hf dz + hf_target [x_s; u_s]
<= hf_rhs (physical units); rows that act on the target alone (Theta's) are the set's assumption
and are stored apart (``target_rows``, ``target_rhs``).
"""

from __future__ import annotations

import numpy as np

from autopilot.control.design import sets

#: the longitudinal targets are shrunk into this fraction of Z and V by the tracking (``_solve_lon``)
LON_TARGET_FRACTION = 0.9
#: the lateral targets the terminal set is made for: steady turns inside this fraction of Z and V
#: (one outside is not admissible, no terminal set can hold it: the tracking clamps its lateral
#: target into Theta_lat, ``Tracking._solve_lat``)
LAT_TARGET_FRACTION = 0.99
#: index of h~ in the longitudinal state (its target is always 0: h~ is measured from the reference)
H_INDEX = 4
#: index of phi in the lateral state
PHI_INDEX = 3


def _box_rows(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    k = len(lo)
    return np.vstack([np.eye(k), -np.eye(k)]), np.concatenate([hi, -lo])


def _steady_rows(ad: np.ndarray, bd: np.ndarray, bound: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|(A - I) x_s + B u_s| <= bound as rows on [x_s; u_s]."""
    steady = np.hstack([ad - np.eye(ad.shape[0]), bd])
    return np.vstack([steady, -steady]), np.concatenate([bound, bound])


def _target_polytope(
    ad: np.ndarray,
    bd: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    steady_bound: np.ndarray,
    pinned: tuple[int, ...] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Rows, rhs on theta = [x_s; u_s] of {lo <= theta <= hi, |(A - I) x_s + B u_s| <= steady_bound,
    theta_j = 0 for j in pinned}: the box, then the steady-state rows, then +-e_j <= 0 per pinned j."""
    box_r, box_h = _box_rows(lo, hi)
    st_r, st_h = _steady_rows(ad, bd, steady_bound)
    pin = np.zeros((2 * len(pinned), box_r.shape[1]))
    for k, j in enumerate(pinned):
        pin[2 * k, j], pin[2 * k + 1, j] = 1.0, -1.0
    return np.vstack([box_r, st_r, pin]), np.concatenate([box_h, st_h, np.zeros(len(pin))])


def lon_targets(
    ad: np.ndarray,
    bd: np.ndarray,
    z_max: np.ndarray,
    v_min: np.ndarray,
    v_max: np.ndarray,
    d_limit: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Theta_lon = {[x_s; u_s] : |x_s| <= 0.9 z_max, 0.9 v_min <= u_s <= 0.9 v_max, h_s = 0,
    |(A - I) x_s + B u_s| <= d_limit}.

    Every target ``Tracking._solve_lon`` returns is in it: the steady state under a disturbance
    estimate c d (|d| <= d_limit per tick, c <= 1) shrunk into 0.9 Z x 0.9 V, with h_s = 0 (h~ is
    measured from the reference)."""
    f = LON_TARGET_FRACTION
    lo, hi = np.concatenate([-f * z_max, f * v_min]), np.concatenate([f * z_max, f * v_max])
    return _target_polytope(ad, bd, lo, hi, d_limit, pinned=(H_INDEX,))


def lat_targets(
    ad: np.ndarray,
    bd: np.ndarray,
    z_max: np.ndarray,
    v_min: np.ndarray,
    v_max: np.ndarray,
    d_limit: np.ndarray,
    roll_limit: float,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Theta_lat, an outer polytope of the steady turns ``Tracking.targets`` asks for, and its roll
    bound phi_max = min(roll_limit, 0.99 z_max_phi) (rad).

    The tracking solves (A - I) x~ + B u_s = -d, phi~ = sin(phi), then sets the target's phi entry to
    phi: (A - I) x_s + B u_s = -d + (A - I) e_phi (phi - sin phi), and |phi - sin phi| <=
    phi_max - sin(phi_max). So Theta_lat = {x_s in 0.99 Z, |phi_s| <= phi_max, u_s in 0.99 V,
    |(A - I) x_s + B u_s| <= d_limit + |(A - I) e_phi| (phi_max - sin phi_max)}. A turn (or an
    estimate) beyond it is not admissible, no terminal set can hold it (the 35 deg roll reference
    limit is beyond X's 0.6 rad): the tracking clamps the lateral target into Theta_lat
    (``Tracking._solve_lat``).
    """
    f = LAT_TARGET_FRACTION
    phi_max = min(roll_limit, f * z_max[PHI_INDEX])
    hi = np.concatenate([f * z_max, f * v_max])
    hi[PHI_INDEX] = phi_max
    lo = np.concatenate([-hi[: len(z_max)], f * v_min])
    slack = np.abs((ad - np.eye(ad.shape[0]))[:, PHI_INDEX]) * (phi_max - np.sin(phi_max))
    rows, rhs = _target_polytope(ad, bd, lo, hi, d_limit + slack)
    return rows, rhs, float(phi_max)


def terminal_set(
    a_t: np.ndarray,
    k_lqr: np.ndarray,
    z_box: tuple[np.ndarray, np.ndarray],
    v_box: tuple[np.ndarray, np.ndarray],
    targets: tuple[np.ndarray, np.ndarray],
    scale: np.ndarray,
    disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """O_inf of (e, theta) for e+ = A_t e (+ E w), theta+ = theta (Limon et al. 2008; with a
    disturbance (E, wbar), the robust set of Kolmanovsky & Gilbert 1998).

    Constraints: e + x_s in Z = [z_lo, z_hi], K_lqr e + u_s in V = [v_lo, v_hi], theta in Theta
    (``targets`` = rows, rhs on theta = [x_s; u_s]). Gilbert-Tan (``sets.max_invariant_set``) in
    coordinates scaled by ``scale`` = [x_max; u_half]. Returns (hf, hf_target, hf_rhs, source, k*)
    with the rows on theta alone dropped; source[r] indexes [I; -I; K; -K].
    """
    n, m = k_lqr.shape[1], k_lqr.shape[0]
    t_rows, t_rhs = targets
    eye_x, zero_u = np.eye(n), np.zeros((n, m))
    sel_u = np.hstack([np.zeros((m, n)), np.eye(m)])
    base = np.block(
        [
            [eye_x, eye_x, zero_u],
            [-eye_x, -eye_x, -zero_u],
            [k_lqr, sel_u],
            [-k_lqr, -sel_u],
        ]
    )
    rows = np.vstack([base, np.hstack([np.zeros((len(t_rhs), n)), t_rows])])
    rhs = np.concatenate([z_box[1], -z_box[0], v_box[1], -v_box[0], t_rhs])
    d_aug = np.concatenate([scale[:n], scale])
    a_aug = np.zeros((2 * n + m, 2 * n + m))
    a_aug[:n, :n] = a_t * scale[None, :n] / scale[:n, None]
    a_aug[n:, n:] = np.eye(n + m)
    dist = None
    if disturbance is not None:
        e_map, w_max = disturbance
        dist = (np.vstack([e_map / scale[:n, None], np.zeros((n + m, e_map.shape[1]))]), w_max)
    h, b, src, k_star = sets.max_invariant_set(a_aug, rows * d_aug[None, :], rhs, disturbance=dist)
    h = h / d_aug[None, :]
    on_e = np.linalg.norm(h[:, :n] * scale[None, :n], axis=1) > 1e-12
    return h[on_e, :n], h[on_e, n:], b[on_e], src[on_e], k_star


def slice_rhs(hf_target: np.ndarray, hf_rhs: np.ndarray, xs: np.ndarray, us: np.ndarray) -> np.ndarray:
    """The right-hand side of the slice {dz : hf dz <= hf_rhs - hf_target [x_s; u_s]} at one target."""
    return hf_rhs - hf_target @ np.concatenate([xs, us])
