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

#: the paper's additive disturbance boxes W (Section V): what the plant adds to its state once per
#: 0.1 s (sim/plant.py ``paper_disturbance``)
W_LONG_PAPER = np.array([1e-2, 1e-6, 1e-6, 1e-6, 1e-3])
W_LAT_PAPER = np.array([1e-2, 1e-6, 1e-6, 1e-6])

#: The design W (version 4 on): the one-step error w_k = x_{k+1} - (A x_k + B u_k + d_k) of the
#: design's linear model with the offset-free estimate d, as measured on the nonlinear plant, per
#: state, rounded up to two significant digits. The paper's W is not what the tube's error dynamics
#: see: it lands on the state at the start of each 0.1 s period, so the sampled model meets it as
#: A_d W (q, p, r: 500 to 1650 x the paper's 1e-6 in level flight with nothing else), and the linear
#: model at the design point misses the +-10 % airspeed, mass and inertia spread (the roll effectiveness
#: alone: 0.04 rad/s of p on a roll-in), the turn (Euler-angle and load-factor coupling the
#: level-flight model lacks) and the non-equilibrium start of a spread plant before d has converged.
#: Measured on runs disjoint from the acceptance Monte Carlo's (seeds 1000..1059, manoeuvre seed 7),
#: 3 m/s wind, +-10 % spread, the paper's W, flying the version-3 design (the paper's W) with the
#: references shaped at a 20 deg/s roll rate (shaping.py) and the running-mean start of d:
#:   python benchmarks/tube_residual.py --runs 60 --spread 0.1 --wind 3 --seeds-from 1000 --manoeuvre-seed 7
#: (max over the phases start/step/level/turn; u, h from the paper's W itself, alpha, q and p from the
#: start and roll-in transients). Flown as shipped (60 deg/s roll, the version-4 tube, mayne's cost on
#: z0 - x) the same runs stay inside it in level flight and turns (99.7-100 % of ticks), exceed it in
#: the first second (p, phi up to 4.5 x, u, theta, h up to 1.7 x) and in steps (u, h up to 2.1 x):
#: w in W on 98.3 % of ticks; the tube still contained x - z on every tick of the 200-run Monte Carlo
#: (docs/architecture.md). The paper's W stays reported next to it (``cropwing design``).
W_LONG_FLOWN = np.array([0.021, 0.0052, 0.0074, 0.035, 0.014])
W_LAT_FLOWN = np.array([0.031, 0.041, 0.0090, 0.0030])

#: airframes whose design W has been measured (the weights above); the MH850 with the default weights
MEASURED_W_AIRFRAMES = ("mh850",)


def design_w(airframe: str, weights: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(W_long, W_lat, source) the tube of (airframe, weight set) is sized for: the measured W of
    the MH850 with the default weights ("measured"); the paper's W otherwise ("paper"). The paper's
    weight set is the paper's design as written, W included: its elevator moves up to 18 deg per MPC
    tick, the surfaces slew for several physics steps and the one-step model error reaches 0.33 rad/s
    on q (benchmarks/tube_residual.py --weights paper), a W for which no tube leaves a non-empty Z. The
    Aerosonde's measured error (p 0.11 rad/s at the roll-in, u 0.068 m/s at the start of a +-10 %
    airspeed spread at 22 m/s) empties its Z too, so it keeps the paper's W: both fly a tube that
    the measured error leaves, and their containment is reported as measured."""
    if airframe in MEASURED_W_AIRFRAMES and weights == "default":
        return W_LONG_FLOWN, W_LAT_FLOWN, "measured"
    return W_LONG_PAPER, W_LAT_PAPER, "paper"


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
