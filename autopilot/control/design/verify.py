"""The properties a stored design claims, checked by LP on the artifact itself (`cropwing design
--check`, and the tests): K_tube stabilises every parameter vertex, the tube S is RPI and gives the
tightening, the terminal sets are invariant and admissible at sampled targets of Theta, and
Chisci's robust terminal condition A_t Z_f + A_K^N W subset of Z_f holds.

Also measured, to show what the target-dependent set changed: the zero-target set of design
version 2 (Gilbert-Tan at x_s = 0, rows shifted by their source row at the target) on the same
targets.
"""

from __future__ import annotations

import numpy as np

from autopilot.control.artifact import AxisDesign, shift_rows
from autopilot.control.design import sets
from autopilot.control.design.lmi import spectral_radii

#: LP tolerance of the checks, relative to a constraint's scale
TOL = 1e-7


def sample_targets(rows: np.ndarray, rhs: np.ndarray, count: int, seed: int) -> np.ndarray:
    """``count`` targets in the polytope {rows t <= rhs} (seeded): random convex combinations of
    its vertices found by LPs with random objectives. Returns shape (count, dim)."""
    rng = np.random.default_rng(seed)
    vertices = np.array([_argmax(rng.normal(size=rows.shape[1]), rows, rhs) for _ in range(4 * count)])
    out = []
    for _ in range(count):
        pick = vertices[rng.choice(len(vertices), size=3, replace=False)]
        weights = rng.dirichlet(np.full(3, 0.3))
        out.append(weights @ pick)
    return np.array(out)


def _argmax(c: np.ndarray, rows: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    from scipy.optimize import linprog

    res = linprog(-c, A_ub=rows, b_ub=rhs, bounds=[(None, None)] * len(c), method="highs")
    if res.status != 0:
        raise sets.DesignError(f"target polytope LP failed: {res.message}")
    return res.x


def constraint_rows(axis: AxisDesign, z_max: np.ndarray, v_lo: np.ndarray, v_hi: np.ndarray):
    """([I; -I; K; -K], rhs) of z in [-z_max, z_max], K dz + u_s in [v_lo, v_hi] at the zero target."""
    n = len(z_max)
    rows = np.vstack([np.eye(n), -np.eye(n), axis.k_lqr, -axis.k_lqr])
    return rows, np.concatenate([z_max, z_max, v_hi, -v_lo])


def slice_holds(
    axis: AxisDesign,
    hf: np.ndarray,
    hf_target: np.ndarray,
    hf_rhs: np.ndarray,
    target: np.ndarray,
    boxes: tuple[np.ndarray, np.ndarray, np.ndarray],
    disturbance: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[bool, bool]:
    """(invariant, admissible) of the slice {dz : hf dz <= hf_rhs - hf_target t} at target t = [x_s; u_s]:
    invariant under dz+ = A_t dz (+ E w, robustly, with a ``disturbance``), and inside z in
    [-z_max, z_max], K_lqr dz + u_s in [v_lo, v_hi] (``boxes`` = (z_max, v_lo, v_hi)), by LP."""
    n = axis.ad.shape[0]
    rhs = hf_rhs - hf_target @ target
    a_t = axis.ad + axis.bd @ axis.k_lqr
    scale = max(1.0, float(np.max(np.abs(rhs))))
    try:
        invariant = sets.is_positively_invariant(a_t, hf, rhs, tol=TOL * scale, disturbance=disturbance)
        rows, bound = constraint_rows(axis, *boxes)
        shifted = bound - np.concatenate([target[:n], -target[:n], target[n:], -target[n:]])
        admissible = all(
            sets.row_max(c, hf, rhs) <= shifted[r] + TOL * max(1.0, abs(bound[r])) for r, c in enumerate(rows)
        )
    except sets.DesignError:  # an empty slice: holds nothing
        return False, False
    return invariant, admissible


def zero_target_set(axis: AxisDesign) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hf, hf_target, hf_rhs) of design version 2's terminal set: the maximal invariant set of A_t in
    Z x V at the zero target (scaled Gilbert-Tan), each row shifted by its source row at a target."""
    n, m = axis.ad.shape[0], axis.bd.shape[1]
    rows, rhs = constraint_rows(axis, axis.z_max, axis.v_min, axis.v_max)
    dx = np.diag(axis.x_max)
    a_t = np.linalg.solve(dx, (axis.ad + axis.bd @ axis.k_lqr) @ dx)
    h, b, src, _ = sets.max_invariant_set(a_t, rows @ dx, rhs)
    return h @ np.linalg.inv(dx), shift_rows(src, n, m), b


def terminal_counts(axis: AxisDesign, count: int = 20, seed: int = 0) -> dict:
    """How many of ``count`` targets sampled over Theta the terminal set holds at (invariant and
    admissible), for the shipped set and the zero-target shifted set of version 2; for Chisci's set,
    at how many its slice is not empty (``chisci_targets``) and how many of those it holds at."""
    targets = sample_targets(axis.target_rows, axis.target_rhs, count, seed)
    boxes = (axis.z_max, axis.v_min, axis.v_max)
    old = zero_target_set(axis)
    big_n = axis.horizon
    chisci_boxes = (
        axis.x_max - axis.stage_f_support[big_n],
        axis.u_min + axis.stage_kf_support[big_n],
        axis.u_max - axis.stage_kf_support[big_n],
    )
    a_k = axis.ad + axis.bd @ axis.k_tube
    dist = (np.linalg.matrix_power(a_k, big_n), axis.w_max)
    out = {
        "targets": count,
        "new": 0,
        "old": 0,
        "old_invariant": 0,
        "old_admissible": 0,
        "chisci_targets": 0,
        "chisci": 0,
    }
    for t in targets:
        out["new"] += all(slice_holds(axis, axis.hf, axis.hf_target, axis.hf_rhs, t, boxes))
        inv, adm = slice_holds(axis, *old, t, boxes)
        out["old"] += inv and adm
        out["old_invariant"] += inv
        out["old_admissible"] += adm
        # Chisci's set may hold fewer targets: its rhs is tightened by sum_j h(A_t^j A_K^N W), which a
        # slow A_t makes larger than a target's margin. Its slice at t is non-empty iff it holds
        # dz = 0 (an invariant set of a Schur A_t holds the origin if it holds anything).
        if np.all(axis.hf_chisci_target @ t <= axis.hf_chisci_rhs):
            out["chisci_targets"] += 1
            args = (axis.hf_chisci, axis.hf_chisci_target, axis.hf_chisci_rhs, t, chisci_boxes, dist)
            out["chisci"] += all(slice_holds(axis, *args))
    return out


def tube_holds(axis: AxisDesign) -> dict[str, bool]:
    """The tube S = {f_rows e <= f_rhs} is RPI for e+ = A_K e + w (LP), and f_support, kf_support and
    the tightened boxes are its supports (Z = X - S, V = U - K S)."""
    n = axis.ad.shape[0]
    a_k = axis.ad + axis.bd @ axis.k_tube
    scale = np.maximum(axis.f_support, 1e-300)
    rows_s = axis.f_rows * scale[None, :]
    rpi = sets.is_positively_invariant(
        a_k * scale[None, :] / scale[:, None],
        rows_s,
        axis.f_rhs,
        tol=TOL,
        disturbance=(np.diag(1 / scale), axis.w_max),
    )
    box = np.array([sets.row_max(c * scale, rows_s, axis.f_rhs) for c in np.vstack([np.eye(n), -np.eye(n)])])
    kbox = np.array(
        [sets.row_max(c * scale, rows_s, axis.f_rhs) for c in np.vstack([axis.k_tube, -axis.k_tube])]
    )
    m = len(axis.u_min)

    def close(a, b):
        return bool(np.allclose(a, b, rtol=1e-6, atol=1e-12))

    supports = close(np.maximum(box[:n], box[n:]), axis.f_support) and close(
        np.maximum(kbox[:m], kbox[m:]), axis.kf_support
    )
    tightening = (
        close(axis.z_max, axis.x_max - axis.f_support)
        and close(axis.z_min, -axis.x_max + axis.f_support)
        and close(axis.v_max, axis.u_max - axis.kf_support)
        and close(axis.v_min, axis.u_min + axis.kf_support)
    )
    return {"tube_rpi": bool(rpi), "tube_supports": supports, "tightening": tightening}


def verify_axis(axis: AxisDesign, vertices: list[tuple[np.ndarray, np.ndarray]], count: int = 20) -> dict:
    """Every property above for one axis: booleans, the terminal counts, and the vertex radii."""
    radii = spectral_radii(vertices, axis.k_tube)
    out = {"vertex_stable": max(radii) < 1.0, "max_spectral_radius": max(radii), **tube_holds(axis)}
    counts = terminal_counts(axis, count)
    out["terminal_targets"] = counts
    out["terminal_invariant"] = counts["new"] == counts["targets"]
    out["chisci_condition"] = counts["chisci"] == counts["chisci_targets"] > 0
    return out


#: the boolean properties; --check fails if one is False
PROPERTIES = (
    "vertex_stable",
    "tube_rpi",
    "tube_supports",
    "tightening",
    "terminal_invariant",
    "chisci_condition",
)
