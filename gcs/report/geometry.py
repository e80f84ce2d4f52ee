"""Local-frame geometry for the report (pure): lat/lon -> east/north metres, legs, cross-track error.

The local frame is the east-north-up tangent plane at home (pymap3d, WGS84); heights come from the
messages, never from the ENU up component (which drops away from the plane with distance).
"""

from __future__ import annotations

import numpy as np
import pymap3d


def to_en(lat, lon, origin: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """East and north (m) of ``lat``/``lon`` (deg) from ``origin`` (lat deg, lon deg, alt m)."""
    e, n, _ = pymap3d.geodetic2enu(
        np.asarray(lat, float), np.asarray(lon, float), origin[2], origin[0], origin[1], origin[2]
    )
    return np.asarray(e, float), np.asarray(n, float)


def cross_track(e, n, a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    """Signed distance (m) of points (e, n) from the line a -> b, positive right of the direction of
    travel (the cross-product form of the paper's CTE, defined for every leg direction); for a
    zero-length leg, the unsigned distance to the point a."""
    de, dn = b[0] - a[0], b[1] - a[1]
    length = np.hypot(de, dn)
    if length == 0.0:
        return np.hypot(np.asarray(e) - a[0], np.asarray(n) - a[1])
    return ((np.asarray(e) - a[0]) * dn - (np.asarray(n) - a[1]) * de) / length
