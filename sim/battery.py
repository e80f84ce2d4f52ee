"""The battery and the electrical side of the propulsion: what the motor draws, how the pack sags and
empties. Pure (no clock, no I/O); the plant (sim/plant.py) steps it with its own physics steps.

Pack: ``cells`` LiPo cells in series, ``capacity_mah`` of charge, a lumped ``resistance_ohm``
(cells, wiring, connectors). The open-circuit voltage per cell follows :data:`OCV_CURVE`, a
piecewise-linear curve of the state of charge (a typical LiPo resting curve, 4.20 V full, 3.30 V
empty); under a load of ``I`` amperes the terminal voltage is ``V = V_oc(soc) - I R`` (the sag).

Load: the electrical power the pack delivers,
``P = P_ideal / propulsive_efficiency + avionics_w``, where ``P_ideal`` (W) is the actuator-disk
(momentum theory) power of the propeller's thrust ``T`` (N) at airspeed ``Va`` (m/s) through its disk
of area ``A`` (m^2) in air of density ``rho`` (kg/m^3): ``P_ideal = T (Va + v_i)`` with the induced
velocity ``v_i = -Va/2 + sqrt(Va^2/4 + T/(2 rho A))`` (so a static thrust costs power too);
``propulsive_efficiency`` lumps what the ideal disk leaves out (blade profile losses, motor, ESC). A
windmilling propeller (``T <= 0``) draws nothing and charges nothing. The current is the one that
delivers ``P`` at the sagged voltage, ``I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R)``; beyond the pack's
maximum power ``V_oc^2 / (4 R)`` it delivers that maximum.

Flat: once the charge is used up or the terminal voltage under load falls below
``cells x cutoff_v_per_cell``, the speed controller's low-voltage cutoff latches and the motor gets
nothing from then on (the plant's throttle gives no thrust); the avionics still draw.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, replace
from typing import NamedTuple

#: (state of charge 0..1, open-circuit volts per cell) of a LiPo cell at rest
OCV_CURVE: tuple[tuple[float, float], ...] = (
    (0.00, 3.30),
    (0.05, 3.50),
    (0.10, 3.60),
    (0.20, 3.70),
    (0.30, 3.75),
    (0.40, 3.79),
    (0.50, 3.83),
    (0.60, 3.87),
    (0.70, 3.92),
    (0.80, 3.97),
    (0.90, 4.08),
    (1.00, 4.20),
)
_SOC = tuple(s for s, _ in OCV_CURVE)
#: every breakpoint of OCV_CURVE lies on this grid of the state of charge, so linear interpolation on
#: the grid is the same curve (and a lookup without a search: the plant evaluates it every step)
_GRID_STEPS = 20

#: milliampere-hours in one ampere-second
MAH_PER_AS = 1000.0 / 3600.0


def _curve_ocv(soc: float) -> float:
    """OCV_CURVE interpolated at ``soc`` in 0..1 (by search)."""
    i = min(bisect_right(_SOC, soc), len(OCV_CURVE) - 1)
    (s0, v0), (s1, v1) = OCV_CURVE[i - 1], OCV_CURVE[i]
    return v0 + (v1 - v0) * (soc - s0) / (s1 - s0)


_GRID = tuple(_curve_ocv(k / _GRID_STEPS) for k in range(_GRID_STEPS + 1))
assert all(round(s * _GRID_STEPS, 9).is_integer() for s in _SOC)


def cell_ocv(soc: float) -> float:
    """Open-circuit volts of one cell at state of charge ``soc`` (clipped to 0..1): OCV_CURVE."""
    x = (0.0 if soc < 0.0 else 1.0 if soc > 1.0 else soc) * _GRID_STEPS
    i = int(x)
    if i >= _GRID_STEPS:
        return _GRID[_GRID_STEPS]
    return _GRID[i] + (_GRID[i + 1] - _GRID[i]) * (x - i)


def ideal_power_w(thrust_n: float, airspeed_mps: float, rho_kgm3: float, disk_area_m2: float) -> float:
    """Actuator-disk power (W) of ``thrust_n`` at ``airspeed_mps`` (see the module docstring); 0 for no
    or negative thrust."""
    if thrust_n <= 0.0:
        return 0.0
    va = max(airspeed_mps, 0.0)
    induced = -0.5 * va + math.sqrt(0.25 * va * va + thrust_n / (2.0 * rho_kgm3 * disk_area_m2))
    return thrust_n * (va + induced)


@dataclass(frozen=True)
class BatterySpec:
    """One airframe's pack and electrical loads (the ``[battery]`` table of sim/airframes/*.toml):
    cells in series, capacity (mAh), lumped internal resistance (ohm), the speed controller's cutoff
    (V per cell, under load), the propulsive efficiency (0..1: electrical -> ideal disk power) and the
    constant avionics and payload load (W)."""

    cells: int
    capacity_mah: float
    resistance_ohm: float
    cutoff_v_per_cell: float
    propulsive_efficiency: float
    avionics_w: float

    def with_capacity(self, capacity_mah: float) -> BatterySpec:
        """The same pack with another capacity (mAh): ``cropwing sim --battery-mah``."""
        if not (math.isfinite(capacity_mah) and capacity_mah > 0):
            raise ValueError(f"battery capacity must be a positive number of mAh, got {capacity_mah!r}")
        return replace(self, capacity_mah=float(capacity_mah))

    @property
    def full_v(self) -> float:
        """Open-circuit volts of the full pack."""
        return self.cells * cell_ocv(1.0)

    @property
    def cutoff_v(self) -> float:
        return self.cells * self.cutoff_v_per_cell


class BatteryReading(NamedTuple):
    """What a power module measures: terminal voltage (V), current (A, positive discharging), charge
    used (mAh), energy used (Wh), remaining charge (0..1 of capacity) and whether the cutoff latched."""

    voltage_v: float
    current_a: float
    consumed_mah: float
    consumed_wh: float
    remaining: float
    flat: bool


class Battery:
    """The pack's state: charge used (mAh) and energy used (Wh), the last load, the cutoff latch.
    Starts full (``consumed_mah`` 0), the avionics already drawing (the first reading's load)."""

    def __init__(self, spec: BatterySpec) -> None:
        self.spec = spec
        self.consumed_mah = 0.0
        self.consumed_wh = 0.0
        self.flat = False
        self._current_a, self._voltage_v = self.load(spec.avionics_w)

    @property
    def soc(self) -> float:
        """State of charge, 0..1."""
        return max(0.0, 1.0 - self.consumed_mah / self.spec.capacity_mah)

    def demand_w(self, thrust_n: float, airspeed_mps: float, rho_kgm3: float, disk_area_m2: float) -> float:
        """Electrical power (W) the motor and avionics ask for (the motor nothing once flat)."""
        spec = self.spec
        if self.flat or thrust_n <= 0.0:
            return spec.avionics_w
        motor = ideal_power_w(thrust_n, airspeed_mps, rho_kgm3, disk_area_m2)
        return motor / spec.propulsive_efficiency + spec.avionics_w

    def load(self, power_w: float) -> tuple[float, float]:
        """(current A, terminal voltage V) that deliver ``power_w`` now (no state change)."""
        spec = self.spec
        r = spec.resistance_ohm
        ocv = spec.cells * cell_ocv(1.0 - self.consumed_mah / spec.capacity_mah)
        disc = ocv * ocv - 4.0 * r * max(power_w, 0.0)
        current = (ocv - math.sqrt(disc)) / (2.0 * r) if disc > 0.0 else ocv / (2.0 * r)
        return current, ocv - current * r

    def step(self, power_w: float, dt_s: float) -> None:
        """Deliver ``power_w`` for ``dt_s`` seconds: charge and energy out, the cutoff checked."""
        current, volts = self.load(power_w)
        self._current_a, self._voltage_v = current, volts
        self.consumed_mah += current * dt_s * MAH_PER_AS
        self.consumed_wh += current * volts * dt_s * (1.0 / 3600.0)
        if self.consumed_mah >= self.spec.capacity_mah or volts < self.spec.cutoff_v:
            self.flat = True

    def reading(self) -> BatteryReading:
        return BatteryReading(
            self._voltage_v, self._current_a, self.consumed_mah, self.consumed_wh, self.soc, self.flat
        )


def endurance_s(spec: BatterySpec, power_w: float, dt_s: float = 1.0) -> float:
    """Seconds a full pack delivers a constant ``power_w`` until it is flat (the model stepped at
    ``dt_s``)."""
    battery = Battery(spec)
    t = 0.0
    while not battery.flat:
        battery.step(power_w, dt_s)
        t += dt_s
        if t > 1e7:
            return math.inf
    return t
