"""WGS-84 geodesy for the plant: local NED offsets from home <-> latitude, longitude, altitude.

Exact (ECEF round trip, iterated to sub-millimetre), compiled scalar code: it runs once per sensor
sample. Latitudes and longitudes in degrees, altitudes in metres above the ellipsoid (used as AMSL:
the plant has no geoid), offsets in metres north, east, down.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_A = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)
_B = _A * (1.0 - _F)
_EP2 = _E2 / (1.0 - _E2)


@njit(cache=True)
def geodetic_to_ecef(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    n = _A / math.sqrt(1.0 - _E2 * sl * sl)
    r = (n + alt_m) * cl
    return (r * math.cos(lon), r * math.sin(lon), (n * (1.0 - _E2) + alt_m) * sl)


@njit(cache=True)
def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - _E2))
    for _ in range(4):  # converges to < 1e-12 rad in two or three passes near the surface
        sl = math.sin(lat)
        n = _A / math.sqrt(1.0 - _E2 * sl * sl)
        alt = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1.0 - _E2 * n / (n + alt)))
    sl = math.sin(lat)
    n = _A / math.sqrt(1.0 - _E2 * sl * sl)
    alt = p / math.cos(lat) - n
    return math.degrees(lat), math.degrees(lon), alt


@njit(cache=True)
def ned_to_geodetic(frame, north, east, down):
    """(lat_deg, lon_deg, alt_m) of an NED offset from the home described by ``frame``
    (:attr:`LocalFrame.vector`: ECEF origin, then the north, east, down unit vectors)."""
    x = frame[0] + frame[3] * north + frame[6] * east + frame[9] * down
    y = frame[1] + frame[4] * north + frame[7] * east + frame[10] * down
    z = frame[2] + frame[5] * north + frame[8] * east + frame[11] * down
    return ecef_to_geodetic(x, y, z)


class LocalFrame:
    """The NED tangent plane at a home point (lat_deg, lon_deg, alt_m)."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float):
        self.home = (lat_deg, lon_deg, alt_m)
        self._origin = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        lat, lon = math.radians(lat_deg), math.radians(lon_deg)
        sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        # rows: north, east, down unit vectors in ECEF
        self._rot = ((-sl * co, -sl * so, cl), (-so, co, 0.0), (-cl * co, -cl * so, -sl))
        self.vector = np.array(self._origin + self._rot[0] + self._rot[1] + self._rot[2])

    def to_geodetic(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of a point ``north, east, down`` metres from home."""
        return ned_to_geodetic(self.vector, north, east, down)

    def to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """(north, east, down) metres from home of a geodetic point."""
        x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        dx, dy, dz = x - self._origin[0], y - self._origin[1], z - self._origin[2]
        return tuple(r[0] * dx + r[1] * dy + r[2] * dz for r in self._rot)
