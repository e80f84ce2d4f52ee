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

Integers (horizon), names, shapes and the input hash compare exactly: a change there is a
different design, not a different rounding. The mRPI's s is the first power at which a criterion on
A_K^s crosses a threshold: K_tube's 1e-4 uncertainty moves it by about that much relative to
1 - rho(A_K), so it is held to ``MRPI_S_RTOL`` (1e-2).

Polytopes (the tube S and both terminal sets) are compared as sets, not row by row: which rows a
pruning LP finds redundant depends on the last digits of the rhs, so two equal sets may have
different rows. Each must contain the other up to ``SOLVER_RTOL`` of the unit box of the scaled
coordinates (x / x_max, u / u_half; the tube's by its box hull): for every row of one, its maximum
over the other (LP) is at most its rhs plus that tolerance.
"""

from __future__ import annotations

import json

import numpy as np

from autopilot.control.artifact import Artifact, AxisDesign, to_json
from autopilot.control.design.sets import DesignError, row_max

SOLVER_RTOL = 1e-3
MRPI_S_RTOL = 1e-2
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
        "target_rhs",
    }
)
#: AxisDesign fields compared as sets (see the module docstring), by the name reported
SET_FIELDS = {
    "f_rows": ("f_rows", "f_rhs"),
    "hf": ("hf", "hf_target", "hf_rhs", "hf_source"),
    "hf_chisci": ("hf_chisci", "hf_chisci_target", "hf_chisci_rhs"),
}
#: PidGains fields computed by a root search (the sideslip damper) and from it
SEARCH_FIELDS = frozenset({"kv_slip", "kp_course_pid", "ki_course_pid"})


def rtol_for(path: str) -> float:
    """The relative tolerance of the artifact entry at ``path`` ("lon.k_tube", "pid.kv_slip", ...)."""
    section, _, name = path.partition(".")
    if section in ("lon", "lat") and name in LMI_FIELDS:
        return SOLVER_RTOL
    if section in ("lon", "lat") and name == "mrpi_s":
        return MRPI_S_RTOL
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
        for axis in ("lon", "lat"):
            for names in SET_FIELDS.values():
                for name in names:
                    (d[axis] or {}).pop(name, None)
    bad = _first_difference(a, b, "")
    if bad:
        return bad
    for axis in ("lon", "lat"):
        x, y = getattr(fresh, axis), getattr(stored, axis)
        if x is None or y is None:
            if (x is None) != (y is None):
                return axis
            continue
        for label in SET_FIELDS:
            if not _same_set(x, y, label):
                return f"{axis}.{label}"
    return None


def _polytope(axis: AxisDesign, label: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(rows, rhs, scale) of a set field in its scaled coordinates, or None if the axis lacks it.

    Terminal sets live in (dz, x_s, u_s) and are intersected with Theta (target_rows) so they are
    bounded; the tube in e, scaled by its box hull."""
    if label == "f_rows":
        if axis.f_rows is None:
            return None
        return axis.f_rows, axis.f_rhs, np.maximum(axis.f_support, 1e-300)
    hf, target, rhs = (getattr(axis, name) for name in SET_FIELDS[label][:3])
    if hf is None or target is None:
        return None
    n, m = hf.shape[1], len(axis.inputs)
    rows, bounds = np.hstack([hf, target]), rhs
    if axis.target_rows is not None:
        theta = np.hstack([np.zeros((len(axis.target_rhs), n)), axis.target_rows])
        rows, bounds = np.vstack([rows, theta]), np.concatenate([rhs, axis.target_rhs])
    u_half = 0.5 * (axis.u_max - axis.u_min)
    return rows, bounds, np.concatenate([axis.x_max, axis.x_max, u_half])[: n + n + m]


def _same_set(fresh: AxisDesign, stored: AxisDesign, label: str) -> bool:
    """Each set contains the other up to SOLVER_RTOL of the unit box of the scaled coordinates."""
    a, b = _polytope(fresh, label), _polytope(stored, label)
    if a is None or b is None:
        return a is None and b is None
    if a[0].shape[1] != b[0].shape[1]:
        return False
    if a[0].shape == b[0].shape and np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]):
        return True  # the same rows: no LP needed
    scale = b[2]
    for (h1, r1, _), (h2, r2, _) in ((a, b), (b, a)):
        h1s, h2s = h1 * scale[None, :], h2 * scale[None, :]
        for row, rhs in zip(h2s, r2, strict=True):
            try:
                peak = row_max(row, h1s, r1)
            except DesignError:
                return False
            if peak > rhs + SOLVER_RTOL * float(np.sum(np.abs(row))):
                return False
    return True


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
    if path.endswith(".mrpi_s") and isinstance(a, int) and isinstance(b, int):
        return None if abs(a - b) <= MRPI_S_RTOL * max(abs(b), 1) else path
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
