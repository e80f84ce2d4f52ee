"""Does a freshly computed design match a stored artifact? Compared with the accuracy each number is
computed to, never bit for bit: the design runs numerical solvers whose last digits depend on the
machine (BLAS kernels, instruction set, solver versions).

Tolerances, each relative to the largest magnitude of the array (or scalar) compared, so an entry
near zero in a large array is held to the array's scale, not to its own:

- ``SOLVER_RTOL`` (1e-3) for everything downstream of the robust-gain LMI (K_tube, the mRPI tube,
  tightened boxes, their stage-wise supports, the terminal right-hand side). An interior-point SDP
  stops at a duality gap of about 1e-8; the gain K = Y S^-1 is determined only to about the square
  root of that along the flat directions of the optimum (1e-4 of its scale), and 10 times that is
  allowed.
- ``SEARCH_RTOL`` (1e-4) for the PID gains: the sideslip / yaw-rate augmentation is a Nelder-Mead
  optimum (xatol 1e-6 on gains of order 0.01 .. 1) and the course PI is placed from it.
- ``ROUNDING_RTOL`` (1e-7) for the rest: trim (Levenberg-Marquardt to 1e-15), linear models, DARE
  and LQR gain, terminal-set rows; only rounding amplified by the problems' conditioning.

Integers (mRPI s, horizon, terminal row sources), names, shapes and the input hash compare exactly:
a change there is a different design, not a different rounding.
"""

from __future__ import annotations

import json

import numpy as np

from autopilot.control.artifact import Artifact, to_json

SOLVER_RTOL = 1e-3
SEARCH_RTOL = 1e-4
ROUNDING_RTOL = 1e-7
#: absolute floor, for arrays that are exactly zero
ATOL = 1e-12

#: AxisDesign fields computed from the LMI's K_tube
LMI_FIELDS = frozenset(
    {
        "k_tube",
        "mrpi_alpha",
        "f_support",
        "kf_support",
        "z_max",
        "z_min",
        "v_min",
        "v_max",
        "stage_f_support",
        "stage_kf_support",
        "hf_rhs",
    }
)
#: PidGains fields computed from the Nelder-Mead augmentation
SEARCH_FIELDS = frozenset({"kv_slip", "kr_yaw", "kp_course_pid", "ki_course_pid"})


def rtol_for(path: str) -> float:
    """The relative tolerance of the artifact entry at ``path`` ("lon.k_tube", "pid.kv_slip", ...)."""
    section, _, name = path.partition(".")
    if section in ("lon", "lat") and name in LMI_FIELDS:
        return SOLVER_RTOL
    if section == "pid" and name in SEARCH_FIELDS:
        return SEARCH_RTOL
    return ROUNDING_RTOL


def first_difference(fresh: Artifact, stored: Artifact) -> str | None:
    """The first entry ("input_hash", "lon.f_support", ...) where ``stored`` is not ``fresh`` within
    the tolerances above, or None if they match. The summary (timings, solver names) is not compared."""
    if fresh.input_hash != stored.input_hash:
        return "input_hash"
    a, b = json.loads(to_json(fresh)), json.loads(to_json(stored))
    for d in (a, b):
        d.pop("summary")
    return _first_difference(a, b, "")


def _close(a, b, rtol: float) -> bool:
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.shape != y.shape:
        return False
    scale = float(np.max(np.abs(y))) if y.size else 0.0
    return bool(np.all(np.abs(x - y) <= rtol * scale + ATOL))


def _first_difference(a, b, path: str) -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return path or "<keys>"
        for k in sorted(a):
            bad = _first_difference(a[k], b[k], f"{path}.{k}" if path else k)
            if bad:
                return bad
        return None
    if isinstance(a, float) or isinstance(b, float) or (isinstance(a, list) and _is_float_array(a)):
        try:
            return None if _close(a, b, rtol_for(path)) else path
        except (ValueError, TypeError):
            return path
    return None if a == b else path


def _is_float_array(value: list) -> bool:
    """True for a (nested) list whose leaves include a float (integer lists compare exactly)."""
    flat = np.asarray(value, dtype=object).ravel() if value else ()
    return any(isinstance(v, float) for v in flat)
