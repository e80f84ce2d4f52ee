"""Envelope protection: the stage between guidance and control that wins over the mission.

Every controller flies a :class:`~autopilot.control.api.Setpoint`; this stage rewrites it while the
aircraft is outside its envelope, in the priority airspeed > height > bank > path (as ArduPlane's and
PX4's TECS give up height for airspeed, and both fly level before they follow a path again):

- underspeed (true airspeed below ``ENV_SPD_MIN``): airspeed reference raised to at least cruise + 1 m/s,
  altitude reference no higher than where the recovery began (no climb while slow), wings level;
- low (height above home, the ground, below ``ENV_HGT_MIN``): climb to ``ENV_HGT_MIN + ENV_HGT_MARGIN``
  at no less than cruise airspeed, wings level; while also underspeed the height is held instead;
- over-banked (|roll| above ``ENV_ROLL_MAX``): wings level (course held, no roll feed-forward).

"Wings level" is a roll limit of zero on the setpoint, so the course loop asks for no bank whatever
its integral holds. Outside a recovery the altitude reference is still kept at or above
``ENV_HGT_MIN + ENV_HGT_MARGIN`` (where a low recovery ends: a reference at the trigger itself would
start a recovery at every gust), and the course loop's roll limit at or below ``ENV_ROLL_MAX``.

Each condition has a hysteresis (it clears at the threshold plus a margin), so a recovery is flown to
its end. Pure: no clock, no I/O; the vehicle reports the texts it returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autopilot.control.api import Setpoint, VehicleState

#: airspeed above ENV_SPD_MIN (m/s) that ends an underspeed recovery
SPEED_CLEAR_MARGIN_MPS = 1.5
#: the airspeed an underspeed recovery asks above cruise (m/s)
SPEED_RECOVERY_EXTRA_MPS = 1.0
#: bank below ENV_ROLL_MAX (rad) that ends an over-bank recovery
ROLL_CLEAR_MARGIN_RAD = math.radians(10.0)

UNDERSPEED, LOW, OVERBANK = "underspeed", "low", "over-banked"


@dataclass(frozen=True, slots=True)
class Limits:
    """The envelope: minimum true airspeed (m/s), maximum bank (rad), minimum height above home (m,
    0 = no floor), the climb above it a low-height recovery makes (m), and cruise airspeed (m/s)."""

    airspeed_min_mps: float
    roll_max_rad: float
    height_min_m: float
    height_margin_m: float
    cruise_mps: float

    @classmethod
    def from_params(cls, params) -> Limits:
        return cls(
            params["ENV_SPD_MIN"],
            math.radians(params["ENV_ROLL_MAX"]),
            params["ENV_HGT_MIN"],
            params["ENV_HGT_MARGIN"],
            params["AIRSPEED_CRUISE"],
        )


class Envelope:
    """Which recoveries are active (``active``, a set of UNDERSPEED/LOW/OVERBANK) and the setpoint
    they give."""

    def __init__(self) -> None:
        self.active: set[str] = set()
        self._hold_alt_m = 0.0

    def reset(self) -> None:
        self.active.clear()

    def protect(self, state: VehicleState, sp: Setpoint, lim: Limits) -> tuple[Setpoint, list[str]]:
        """The setpoint to fly instead of ``sp`` now, and texts for recoveries begun or ended."""
        before = set(self.active)
        self._update(state, lim)
        if UNDERSPEED in self.active and UNDERSPEED not in before:
            self._hold_alt_m = state.altitude_m
        texts = [f"envelope: {name}, recovering" for name in sorted(self.active - before)]
        texts += [f"envelope: {name} recovered" for name in sorted(before - self.active)]
        # the floor and the bank limit hold outside a recovery too: no mission altitude below the floor
        # (nothing here lands), no bank asked beyond ENV_ROLL_MAX
        floor = lim.height_min_m + lim.height_margin_m
        floored = replace(
            sp,
            altitude_m=sp.altitude_m if lim.height_min_m <= 0 else max(sp.altitude_m, floor),
            roll_limit_rad=min(sp.roll_limit_rad, lim.roll_max_rad),
        )
        if not self.active:
            return floored, texts
        airspeed, altitude = floored.airspeed_mps, floored.altitude_m
        if UNDERSPEED in self.active:
            airspeed = max(airspeed, lim.cruise_mps + SPEED_RECOVERY_EXTRA_MPS)
            # held where the recovery began: a reference that followed the aircraft down would ask
            # for the height it loses
            altitude = min(altitude, self._hold_alt_m)
        elif LOW in self.active:
            # the climb's target is the floor the altitude reference already has
            airspeed = max(airspeed, lim.cruise_mps)
        # any recovery flies wings level: the course held is the one flown now, and no bank is asked
        return replace(
            sp,
            airspeed_mps=airspeed,
            altitude_m=altitude,
            course_rad=state.course_rad,
            roll_feedforward_rad=0.0,
            roll_limit_rad=0.0,
        ), texts

    def _update(self, state: VehicleState, lim: Limits) -> None:
        a = self.active
        v, h, roll = state.airspeed_mps, state.altitude_m, abs(state.roll_rad)
        _hysteresis(
            a, UNDERSPEED, v < lim.airspeed_min_mps, v >= lim.airspeed_min_mps + SPEED_CLEAR_MARGIN_MPS
        )
        floor = lim.height_min_m > 0
        _hysteresis(
            a, LOW, floor and h < lim.height_min_m, not floor or h >= lim.height_min_m + lim.height_margin_m
        )
        _hysteresis(a, OVERBANK, roll > lim.roll_max_rad, roll <= lim.roll_max_rad - ROLL_CLEAR_MARGIN_RAD)


def _hysteresis(active: set[str], name: str, enter: bool, clear: bool) -> None:
    if enter:
        active.add(name)
    elif clear:
        active.discard(name)
