"""The local tangent plane at home: geodetic (deg, m AMSL) <-> NED metres (via pymap3d)."""

from __future__ import annotations

from dataclasses import dataclass

import pymap3d


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """NED frame with its origin at home (lat/lon in degrees, altitude m AMSL)."""

    lat_deg: float
    lon_deg: float
    alt_m: float

    def to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        n, e, d = pymap3d.geodetic2ned(lat_deg, lon_deg, alt_m, self.lat_deg, self.lon_deg, self.alt_m)
        return float(n), float(e), float(d)

    def to_geodetic(self, north_m: float, east_m: float, down_m: float) -> tuple[float, float, float]:
        lat, lon, alt = pymap3d.ned2geodetic(north_m, east_m, down_m, self.lat_deg, self.lon_deg, self.alt_m)
        return float(lat), float(lon), float(alt)
