"""The local tangent plane at home: geodetic (deg, m AMSL) <-> NED metres.

``to_ned`` runs every board tick, so it is WGS-84 geodetic -> ECEF -> NED written out with the
origin's terms precomputed (a few microseconds); ``to_geodetic`` (rare: telemetry with noise,
reposition targets) uses pymap3d. Both treat the altitude as height above the ellipsoid, which is
consistent as long as every conversion does the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pymap3d

_A = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)


def _ecef(lat_rad: float, lon_rad: float, alt_m: float) -> tuple[float, float, float]:
    s, c = math.sin(lat_rad), math.cos(lat_rad)
    n = _A / math.sqrt(1.0 - _E2 * s * s)
    r = (n + alt_m) * c
    return r * math.cos(lon_rad), r * math.sin(lon_rad), (n * (1.0 - _E2) + alt_m) * s


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """NED frame with its origin at home (lat/lon in degrees, altitude m AMSL)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    _origin: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lat, lon = math.radians(self.lat_deg), math.radians(self.lon_deg)
        object.__setattr__(
            self,
            "_origin",
            (_ecef(lat, lon, self.alt_m), math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)),
        )

    def to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        (x0, y0, z0), slat, clat, slon, clon = self._origin
        x, y, z = _ecef(math.radians(lat_deg), math.radians(lon_deg), alt_m)
        dx, dy, dz = x - x0, y - y0, z - z0
        t = clon * dx + slon * dy
        north = -slat * t + clat * dz
        east = -slon * dx + clon * dy
        up = clat * t + slat * dz
        return north, east, -up

    def to_geodetic(self, north_m: float, east_m: float, down_m: float) -> tuple[float, float, float]:
        lat, lon, alt = pymap3d.ned2geodetic(north_m, east_m, down_m, self.lat_deg, self.lon_deg, self.alt_m)
        return float(lat), float(lon), float(alt)
