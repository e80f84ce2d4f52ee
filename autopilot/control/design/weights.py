"""Constraint boxes, disturbance sets and weights of the tube design, per axis.

Everything is expressed in physical deviation units (SI, rad) about trim; ``scaled`` maps a weight
given in scaled coordinates (x~ = x / x_max, u~ = u / u_half) back to physical units, so the Table I
weights (physical) and the default weights (scaled, Bryson-like) meet in one place.
"""

from __future__ import annotations

import numpy as np

LON_STATES = ("u", "alpha", "theta", "q", "h")
LON_INPUTS = ("throttle", "elevator")
LAT_STATES = ("v", "p", "r", "phi")
LAT_INPUTS = ("aileron",)

#: state box half-widths X (deviation from trim): m/s, rad, rad, rad/s, m (h: from the altitude reference)
LON_X_MAX = np.array([4.0, 0.12, 0.5, 1.5, 20.0])
#: m/s, rad/s, rad/s, rad
LAT_X_MAX = np.array([6.0, 2.0, 1.0, 0.6])

#: the paper's additive disturbance boxes W (Section V)
W_LONG_PAPER = np.array([1e-2, 1e-6, 1e-6, 1e-6, 1e-3])
W_LAT_PAPER = np.array([1e-2, 1e-6, 1e-6, 1e-6])

#: Table I weights, physical units, the paper's state and input order (same as ours)
PAPER_Q_LON = np.diag([1e6, 4e1, 4e1, 4e1, 1e5])
PAPER_R_LON = np.diag([4e2, 3e-6])
PAPER_Q_LAT = np.diag([1e1, 1e1, 1e1, 1e4])
PAPER_R_LAT = np.diag([1e6])

#: default weights in scaled coordinates, tuned for reference tracking
DEFAULT_QS_LON = np.diag([30.0, 1.0, 1.0, 1.0, 60.0])
DEFAULT_RS_LON = np.diag([1.0, 1.0])
DEFAULT_QS_LAT = np.diag([1.0, 1.0, 1.0, 60.0])
DEFAULT_RS_LAT = np.diag([1.0])

WEIGHT_SETS = ("default", "paper")


def unscale(w_scaled: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Weight on scaled coordinates -> weight on physical ones: W = D^-1 W~ D^-1, D = diag(scale)."""
    d = np.diag(1.0 / scale)
    return d @ w_scaled @ d


#: index of phi in LAT_STATES: Q_lat(4,4) of the paper (1-based) is Q_lat[PHI, PHI] here
PHI = LAT_STATES.index("phi")


def weights(
    axis: str, name: str, x_max: np.ndarray, u_half: np.ndarray, q_lat_phi: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) in physical units for axis "lon"/"lat" and weight set ``name`` ("default" or "paper").

    ``q_lat_phi`` multiplies the set's roll weight Q_lat(4,4) (the paper's HIL retune); a factor
    scales the physical and the scaled weight alike, so it means the same for both sets.
    """
    if name not in WEIGHT_SETS:
        raise ValueError(f"unknown weights {name!r} (choose from {', '.join(WEIGHT_SETS)})")
    if not (np.isfinite(q_lat_phi) and q_lat_phi > 0):
        raise ValueError(f"Q_lat(4,4) factor {q_lat_phi!r} must be a positive number")
    if name == "paper":
        q, r = (PAPER_Q_LON, PAPER_R_LON) if axis == "lon" else (PAPER_Q_LAT, PAPER_R_LAT)
    else:
        qs, rs = (DEFAULT_QS_LON, DEFAULT_RS_LON) if axis == "lon" else (DEFAULT_QS_LAT, DEFAULT_RS_LAT)
        q, r = unscale(qs, x_max), unscale(rs, u_half)
    if axis == "lat":
        q = q.copy()
        q[PHI, PHI] *= q_lat_phi
    return q, r
