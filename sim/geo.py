"""WGS-84 geodesy for the plant: local NED offsets from home <-> latitude, longitude, altitude.

Exact (ECEF round trip, Bowring's iteration to sub-millimetre), scalar code: it runs once per sensor
sample. Latitudes and longitudes in degrees, altitudes in metres above the ellipsoid (used as AMSL:
the plant has no geoid), offsets in metres north, east, down.
"""

from __future__ import annotations

import math

_A = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)
_B = _A * (1.0 - _F)
_EP2 = _E2 / (1.0 - _E2)


def geodetic_to_ecef(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    n = _A / math.sqrt(1.0 - _E2 * sl * sl)
    r = (n + alt_m) * cl
    return (r * math.cos(lon), r * math.sin(lon), (n * (1.0 - _E2) + alt_m) * sl)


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


class LocalFrame:
    """The NED tangent plane at a home point (lat_deg, lon_deg, alt_m)."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float):
        self.home = (lat_deg, lon_deg, alt_m)
        self._origin = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        lat, lon = math.radians(lat_deg), math.radians(lon_deg)
        sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        # rows: north, east, down unit vectors in ECEF
        self._rot = ((-sl * co, -sl * so, cl), (-so, co, 0.0), (-cl * co, -cl * so, -sl))

    def to_geodetic(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of a point ``north, east, down`` metres from home."""
        (n0, n1, n2), (e0, e1, e2), (d0, d1, d2) = self._rot
        x0, y0, z0 = self._origin
        return ecef_to_geodetic(x0 + n0 * north + e0 * east + d0 * down,
                                y0 + n1 * north + e1 * east + d1 * down,
                                z0 + n2 * north + e2 * east + d2 * down)

    def to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """(north, east, down) metres from home of a geodetic point."""
        x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        dx, dy, dz = x - self._origin[0], y - self._origin[1], z - self._origin[2]
        return tuple(r[0] * dx + r[1] * dy + r[2] * dz for r in self._rot)
