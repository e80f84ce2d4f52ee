"""ISA troposphere (0..11 km): temperature, pressure and density at a geometric altitude AMSL.

Altitudes in metres above mean sea level, temperature K, pressure Pa, density kg/m^3. Geopotential and
geometric altitude are not distinguished: below 1 km the difference is under 0.02 %.
"""

from __future__ import annotations

from numba import njit
from scipy.constants import g

T0_K = 288.15
P0_PA = 101325.0
LAPSE_KPM = 0.0065
R_AIR = 287.05287
G0 = g
_EXPONENT = G0 / (R_AIR * LAPSE_KPM)


@njit(cache=True)
def isa_temperature(alt_amsl_m: float) -> float:
    """ISA temperature (K) at ``alt_amsl_m`` (clamped to the troposphere)."""
    h = min(max(alt_amsl_m, -500.0), 11000.0)
    return T0_K - LAPSE_KPM * h


@njit(cache=True)
def isa_pressure(alt_amsl_m: float) -> float:
    """ISA static pressure (Pa) at ``alt_amsl_m``."""
    return P0_PA * (isa_temperature(alt_amsl_m) / T0_K) ** _EXPONENT


@njit(cache=True)
def isa_density(alt_amsl_m: float) -> float:
    """ISA air density (kg/m^3) at ``alt_amsl_m``."""
    return isa_pressure(alt_amsl_m) / (R_AIR * isa_temperature(alt_amsl_m))
