"""Constraint boxes, disturbance sets and weights of the tube design, per axis.

Everything is expressed in physical deviation units (SI, rad) about trim; :func:`unscale` maps a weight
given in scaled coordinates (x~ = x / x_max, u~ = u / u_half) back to physical units, so the Table I
weights (physical) and the default weights (scaled, Bryson-like) meet in one place. The weight sets
are registered by name in ``autopilot/control/registry.py`` (WEIGHTS).
"""

from __future__ import annotations

from dataclasses import dataclass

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


def unscale(w_scaled: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Weight on scaled coordinates -> weight on physical ones: W = D^-1 W~ D^-1, D = diag(scale)."""
    d = np.diag(1.0 / scale)
    return d @ w_scaled @ d


#: index of phi in LAT_STATES: Q_lat(4,4) of the paper (1-based) is Q_lat[PHI, PHI] here
PHI = LAT_STATES.index("phi")


@dataclass(frozen=True)
class WeightSet:
    """Stage weights (Q, R) of both axes, in the state and input order above.

    scaled: the weights act on scaled coordinates (x~ = x / x_max, u~ = u / u_half) and are mapped to
    physical units by :func:`unscale`; else they are physical (SI, rad) already.
    """

    q_lon: np.ndarray
    r_lon: np.ndarray
    q_lat: np.ndarray
    r_lat: np.ndarray
    scaled: bool

    def physical(
        self, axis: str, x_max: np.ndarray, u_half: np.ndarray, q_lat_phi: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Q, R) in physical units for axis "lon" or "lat".

        ``q_lat_phi`` multiplies the set's roll weight Q_lat(4,4) (the paper's HIL retune); a factor
        scales the physical and the scaled weight alike, so it means the same for every set.
        """
        if not (np.isfinite(q_lat_phi) and q_lat_phi > 0):
            raise ValueError(f"Q_lat(4,4) factor {q_lat_phi!r} must be a positive number")
        q, r = (self.q_lon, self.r_lon) if axis == "lon" else (self.q_lat, self.r_lat)
        if self.scaled:
            q, r = unscale(q, x_max), unscale(r, u_half)
        if axis == "lat":
            q = q.copy()
            q[PHI, PHI] *= q_lat_phi
        return q, r


#: Table I of the paper: physical units, the paper's state and input order (same as ours)
PAPER = WeightSet(
    q_lon=np.diag([1e6, 4e1, 4e1, 4e1, 1e5]),
    r_lon=np.diag([4e2, 3e-6]),
    q_lat=np.diag([1e1, 1e1, 1e1, 1e4]),
    r_lat=np.diag([1e6]),
    scaled=False,
)

#: the project's default: scaled coordinates (Bryson-like), tuned for reference tracking
DEFAULT = WeightSet(
    q_lon=np.diag([30.0, 1.0, 1.0, 1.0, 60.0]),
    r_lon=np.diag([1.0, 1.0]),
    q_lat=np.diag([1.0, 1.0, 1.0, 60.0]),
    r_lat=np.diag([1.0]),
    scaled=True,
)
