"""The parametric spread an additive-W tube certifies, per uncertain parameter and axis.

The tube's guarantee needs the model error to lie in W. Along a plan inside the tightened sets
(z in Z, v in V) the error of a vertex model (A_p, B_p) is (A_p - A_0) z + (B_p - B_0) v, whose
component i is at most sum_j |dA_ij| zbar_j + sum_l |dB_il| vbar_l (zbar, vbar: the boxes' half
widths). To first order the error scales with the spread, so a parameter varied by +-s certifies
s * min_i w_i / bound_i(s); the figure is that, taken over both signs. It is what the shipped tube
honestly covers; a tube for multiplicative uncertainty is what would cover more.
"""

from __future__ import annotations

import numpy as np


def lumped_bound(
    nominal: tuple[np.ndarray, np.ndarray],
    vertex: tuple[np.ndarray, np.ndarray],
    z_half: np.ndarray,
    v_half: np.ndarray,
) -> np.ndarray:
    """Per-state bound of |(A_p - A_0) z + (B_p - B_0) v| over the boxes |z| <= z_half, |v| <= v_half."""
    da, db = np.abs(vertex[0] - nominal[0]), np.abs(vertex[1] - nominal[1])
    return da @ z_half + db @ v_half


def certified_spread(
    nominal: tuple[np.ndarray, np.ndarray],
    vertices: dict[float, tuple[np.ndarray, np.ndarray]],
    z_half: np.ndarray,
    v_half: np.ndarray,
    w_max: np.ndarray,
) -> float:
    """The first-order largest relative spread covered by W, from models at spreads ``vertices``
    (signed relative change -> (A_d, B_d)); 0 if the model error has no component W allows for."""
    best = np.inf
    for s, model in vertices.items():
        bound = lumped_bound(nominal, model, z_half, v_half)
        with np.errstate(divide="ignore"):
            ratio = np.where(bound > 0, w_max / bound, np.inf)
        best = min(best, abs(s) * float(np.min(ratio)))
    return float(best)
