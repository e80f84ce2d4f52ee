"""The battery monitor: the power module's latest reading and the low / critical failsafe levels,
decided as ArduPilot's AP_BattMonitor does.

The plant's power module reports on the plant link (docs/hil-link.md: BATTERY_STATUS in the tick);
:func:`reading_from_fields` decodes it. :class:`BatteryMonitor` keeps the latest reading and, at each
reading, checks the thresholds (parameters, ArduPilot's names):

* voltage: below BATT_LOW_VOLT (BATT_CRT_VOLT) without a break for BATT_LOW_TIMER seconds of HIL
  time (so the sag of a climb at full throttle does not trip it); 0 V disables the check;
* charge: the remaining charge BATT_CAPACITY - consumed below BATT_LOW_MAH (BATT_CRT_MAH); 0 disables
  the check, as does BATT_CAPACITY 0.

A level once reached stays (the failsafe does not clear when the voltage recovers at low throttle);
critical implies low. The remaining share is ``1 - consumed / BATT_CAPACITY`` (with BATT_CAPACITY 0:
what the power module says, if anything). The actions (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT) are the
commander's (autopilot/commander.py, :func:`autopilot.commander.battery_failsafe`). Pure: no clock
(HIL time comes in), no I/O.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

UINT16_MAX = 0xFFFF

#: BATT_FS_LOW_ACT / BATT_FS_CRT_ACT values (ArduPlane's numbering, the ones this autopilot flies)
ACTION_NONE = 0
ACTION_RTL = 1
ACTION_LAND = 2
ACTION_TERMINATE = 3
ACTION_NAMES = {ACTION_NONE: "none", ACTION_RTL: "RTL", ACTION_LAND: "land", ACTION_TERMINATE: "terminate"}


class Level(enum.IntEnum):
    """The failsafe level reached (ArduPilot's AP_BattMonitor::Failsafe order)."""

    NONE = 0
    LOW = 1
    CRITICAL = 2


@dataclass(frozen=True, slots=True)
class PowerReading:
    """One power-module reading: terminal voltage (V), current (A, positive discharging; None
    unknown), charge used (mAh), energy used (Wh; None unknown), the module's remaining share (0..1;
    None unknown)."""

    voltage_v: float
    current_a: float | None
    consumed_mah: float
    consumed_wh: float | None
    remaining: float | None


def reading_from_fields(f: tuple) -> PowerReading:
    """BATTERY_STATUS fields in wire order (current_consumed mAh, energy_consumed hJ, temperature,
    voltages[10] mV, current_battery cA, id, function, type, battery_remaining %, ...) -> SI. The
    voltage is the sum of the valid cells (a power module puts the whole pack in cell 0)."""
    cells = [v for v in f[3:13] if v != UINT16_MAX]
    current = None if f[13] == -1 else f[13] * 0.01
    energy = None if f[1] == -1 else f[1] / 36.0  # 36 hJ = 1 Wh
    remaining = None if f[17] == -1 else f[17] / 100.0
    return PowerReading(sum(cells) * 1e-3, current, float(max(f[0], 0)), energy, remaining)


@dataclass(frozen=True, slots=True)
class BatteryFigures:
    """What telemetry reports (SYS_STATUS, BATTERY_STATUS): the reading, the remaining share
    (0..1, None unknown) and the failsafe level."""

    reading: PowerReading
    remaining: float | None
    level: Level


class BatteryMonitor:
    """The latest reading and the failsafe level (see the module docstring)."""

    def __init__(self) -> None:
        self.reading: PowerReading | None = None
        self.level = Level.NONE
        self._below_since_s: dict[Level, float | None] = {Level.LOW: None, Level.CRITICAL: None}

    def remaining_mah(self, params) -> float | None:
        """BATT_CAPACITY - consumed (mAh), None without a reading or a capacity."""
        capacity = params["BATT_CAPACITY"]
        if self.reading is None or capacity <= 0:
            return None
        return capacity - self.reading.consumed_mah

    def remaining(self, params) -> float | None:
        """The remaining share 0..1 (see the module docstring), None unknown."""
        left = self.remaining_mah(params)
        if left is not None:
            return min(max(left / params["BATT_CAPACITY"], 0.0), 1.0)
        return None if self.reading is None else self.reading.remaining

    def figures(self, params) -> BatteryFigures | None:
        if self.reading is None:
            return None
        return BatteryFigures(self.reading, self.remaining(params), self.level)

    def update(self, reading: PowerReading, time_s: float, params) -> Level | None:
        """Take a reading at HIL time ``time_s``; the new level when it just rose, else None."""
        self.reading = reading
        reached = Level.NONE
        for level, volt_name, mah_name in (
            (Level.LOW, "BATT_LOW_VOLT", "BATT_LOW_MAH"),
            (Level.CRITICAL, "BATT_CRT_VOLT", "BATT_CRT_MAH"),
        ):
            if self._voltage_low(level, params[volt_name], params["BATT_LOW_TIMER"], time_s):
                reached = level
            left = self.remaining_mah(params)
            if params[mah_name] > 0 and left is not None and left < params[mah_name]:
                reached = level
        if reached > self.level:
            self.level = reached
            return reached
        return None

    def _voltage_low(self, level: Level, threshold_v: float, timer_s: float, time_s: float) -> bool:
        """The voltage has been below ``threshold_v`` for ``timer_s`` (0 V: the check is off)."""
        if threshold_v <= 0 or not math.isfinite(self.reading.voltage_v):
            self._below_since_s[level] = None
            return False
        if self.reading.voltage_v >= threshold_v:
            self._below_since_s[level] = None
            return False
        since = self._below_since_s[level]
        if since is None:
            self._below_since_s[level] = since = time_s
        return time_s - since >= timer_s

    def text(self, level: Level) -> str:
        """ArduPilot's failsafe text: ``Battery 1 is low 13.90V used 3900 mAh``."""
        name = "critical" if level is Level.CRITICAL else "low"
        r = self.reading
        return f"Battery 1 is {name} {r.voltage_v:.2f}V used {r.consumed_mah:.0f} mAh"
