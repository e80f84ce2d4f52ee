"""The energy a planned mission needs from the battery (pure maths, no I/O).

The mission is flown at the plan's airspeed along its path (transit in, lanes, turns) and straight
home (RTL) from the last run-out; ``--end loiter`` is counted home too, since the battery has to bring
the aircraft back. Each straight piece takes its length over the ground speed the plan's wind gives it
(:func:`gcs.planning.wind.ground_speed_mps`, the airspeed held), at the level-flight electrical power

    P(V, n) = P_cruise * [(1 - k) (V / V_cruise)^3 + k n^2 (V_cruise / V)]

(parasite power grows as V^3, induced power as n^2 / V; k is the induced share at cruise). A turn
flown at bank phi (the load factor n = 1 / cos(phi)) costs on top of that the induced power's
(n^2 - 1) for as long as it takes to turn, which is P_cruise k (V_cruise / V) V tan(phi) / g joules
per radian of heading change. The bank is what the turn needs at the plan's turn radius R,
tan(phi) = V Vg / (g R), up to the plan's bank limit; a corner of the path (the turn towards home)
counts at the same bank. A climb (NAV_TAKEOFF from the ground) costs m g dh / (climb efficiency) on
top; descents give nothing back.

The aircraft's figures are :class:`Aircraft`, one row of :data:`AIRCRAFT` per airframe; the lead
calibrates them to the sim's battery model, so each is one line of :data:`MH850`. ``gcs`` does not
read ``sim`` (docs/architecture.md section 1): these are the ground side's own numbers.

Frames: ENU metres in the plan's field frame (x east, y north), headings rad counter-clockwise from
east, wind (north, east) m/s the way the air moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.constants import g

from gcs.planning import wind as wind_mod
from gcs.planning.errors import PlanningError

if TYPE_CHECKING:
    from gcs.planning.planner import SurveyPlan

#: joules in a watt-hour
J_PER_WH = 3600.0


@dataclass(frozen=True)
class Aircraft:
    """An airframe's electrical figures for the energy estimate (units in the names).

    cruise_power_w: electrical power drawn in level, wings-level flight at ``cruise_airspeed_mps``
        in still air, everything on board included.
    induced_share: the part of ``cruise_power_w`` spent against lift-induced drag (grows with the
        load factor squared); the rest grows with the airspeed cubed.
    climb_efficiency: the part of the extra electrical power of a climb that becomes height.
    battery_wh: the full battery's energy; ``reserve`` the fraction of it left unused at landing.
    """

    name: str
    mass_kg: float
    cruise_airspeed_mps: float
    cruise_power_w: float
    induced_share: float
    climb_efficiency: float
    battery_wh: float
    reserve: float

    def __post_init__(self):
        for label, value in (
            ("mass", self.mass_kg),
            ("cruise airspeed", self.cruise_airspeed_mps),
            ("--cruise-power-w", self.cruise_power_w),
            ("--battery-wh", self.battery_wh),
        ):
            if not (_number(value) and value > 0):
                raise PlanningError(f"{label} {value!r} must be a positive number")
        if not (_number(self.induced_share) and 0.0 <= self.induced_share <= 1.0):
            raise PlanningError(f"induced share {self.induced_share!r} is outside [0, 1]")
        if not (_number(self.climb_efficiency) and 0.0 < self.climb_efficiency <= 1.0):
            raise PlanningError(f"climb efficiency {self.climb_efficiency!r} is outside (0, 1]")
        if not (_number(self.reserve) and 0.0 <= self.reserve < 1.0):
            raise PlanningError(f"--reserve {self.reserve!r} is outside [0, 1) (a fraction of the battery)")

    @property
    def usable_wh(self) -> float:
        """Energy (Wh) a mission may take: the battery less the reserve."""
        return self.battery_wh * (1.0 - self.reserve)

    def level_power_w(self, airspeed_mps: float, load_factor: float = 1.0) -> float:
        """Electrical power (W) at ``airspeed_mps`` and ``load_factor`` (lift / weight), level."""
        ratio = airspeed_mps / self.cruise_airspeed_mps
        k = self.induced_share
        return self.cruise_power_w * ((1.0 - k) * ratio**3 + k * load_factor**2 / ratio)

    def turn_j_per_rad(self, airspeed_mps: float, bank_rad):
        """Energy (J) a turn at ``bank_rad`` (a number or an array) costs beyond level flight, per
        radian of heading change."""
        induced_w = self.cruise_power_w * self.induced_share * self.cruise_airspeed_mps / airspeed_mps
        # (n^2 - 1) = tan^2(phi) of the induced power, for V / (g tan(phi)) seconds per radian
        return induced_w * airspeed_mps * np.tan(bank_rad) / g


def _number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


#: the MH850 surrogate (sim/airframes/mh850.toml), one figure a line. Power and battery are the sim's
#: own, measured: 85.7 W electrical at the 13.5 m/s trim 100 m over the 130 m home (3.19 N of thrust,
#: 5.18 A at 16.55 V), from its ``[battery]`` 4S 4300 mAh pack (about 45 min at cruise). The induced
#: share is the airframe's own at cruise: C_L = 0.356 at 13.5 m/s and 100 m,
#: C_Di = C_L^2 / (pi e AR) = 0.0155 against C_D_p = 0.0254.
MH850 = Aircraft(
    name="mh850",
    mass_kg=1.0,
    cruise_airspeed_mps=13.5,
    cruise_power_w=85.7,
    induced_share=0.38,
    climb_efficiency=0.5,
    battery_wh=63.6,  # 4S 4300 mAh LiPo, 14.8 V nominal
    reserve=0.2,
)

#: airframes the estimate knows, by the name ``cropwing fly --airframe`` gives them
AIRCRAFT = {MH850.name: MH850}
DEFAULT_AIRFRAME = MH850.name


def aircraft(
    name: str = DEFAULT_AIRFRAME,
    battery_wh: float | None = None,
    cruise_power_w: float | None = None,
    reserve: float | None = None,
) -> Aircraft:
    """The table's airframe ``name`` with any of its battery, cruise power and reserve overridden."""
    if name not in AIRCRAFT:
        raise PlanningError(f"airframe {name!r} is not one of {', '.join(sorted(AIRCRAFT))}")
    given = {"battery_wh": battery_wh, "cruise_power_w": cruise_power_w, "reserve": reserve}
    return replace(AIRCRAFT[name], **{k: v for k, v in given.items() if v is not None})


@dataclass(frozen=True)
class EnergyEstimate:
    """What a mission takes: flight time (s), ground distance (m) and energy (Wh) by cause."""

    aircraft: Aircraft
    airspeed_mps: float
    time_s: float
    distance_m: float
    level_wh: float
    turn_wh: float
    climb_wh: float

    @property
    def energy_wh(self) -> float:
        return self.level_wh + self.turn_wh + self.climb_wh

    @property
    def usable_wh(self) -> float:
        return self.aircraft.usable_wh

    @property
    def fraction_of_usable(self) -> float:
        return self.energy_wh / self.usable_wh

    @property
    def fits(self) -> bool:
        """Whether one battery flies it and lands with the reserve left."""
        return self.energy_wh <= self.usable_wh

    def line(self) -> str:
        """One human line: energy against the usable battery, flight time, the figures assumed."""
        a = self.aircraft
        minutes = self.time_s / 60.0
        flight = f"{minutes:.0f} min" if minutes >= 10.0 else f"{minutes:.1f} min"
        return (
            f"energy: {self.energy_wh:.1f} Wh of {self.usable_wh:.1f} Wh usable "
            f"({100.0 * self.fraction_of_usable:.0f} %), flight {flight} ({a.name}: "
            f"{a.level_power_w(self.airspeed_mps):.0f} W at {self.airspeed_mps:g} m/s, "
            f"{a.battery_wh:g} Wh battery, {100.0 * a.reserve:g} % reserve)"
        )

    def as_dict(self) -> dict:
        a = self.aircraft
        return {
            "energy_wh": round(self.energy_wh, 3),
            "level_wh": round(self.level_wh, 3),
            "turn_wh": round(self.turn_wh, 3),
            "climb_wh": round(self.climb_wh, 3),
            "time_s": round(self.time_s, 1),
            "distance_m": round(self.distance_m, 1),
            "usable_wh": round(self.usable_wh, 3),
            "fraction_of_usable": round(self.fraction_of_usable, 4),
            "fits_one_battery": self.fits,
            "aircraft": {
                "name": a.name,
                "cruise_power_w": a.cruise_power_w,
                "cruise_airspeed_mps": a.cruise_airspeed_mps,
                "power_at_airspeed_w": round(a.level_power_w(self.airspeed_mps), 2),
                "battery_wh": a.battery_wh,
                "reserve": a.reserve,
                "climb_efficiency": a.climb_efficiency,
                "induced_share": a.induced_share,
            },
        }


def path_estimate(
    points_enu,
    aircraft: Aircraft,
    airspeed_mps: float,
    turn_radius_m: float,
    max_bank_deg: float,
    wind_ne_mps: tuple[float, float] = (0.0, 0.0),
    start_heading_rad: float | None = None,
    climb_m: float = 0.0,
    end_heading_rad: float | None = None,
) -> EnergyEstimate:
    """The estimate for flying an ENU polyline (N, >= 2; m) at ``airspeed_mps`` in a steady wind.

    Turns are the polyline's heading changes (a sampled arc is many small ones), each at the bank
    the plan's ``turn_radius_m`` needs at the local ground speed, at most ``max_bank_deg``.
    start_heading_rad, end_heading_rad: the headings the polyline is entered and left with; the
    change to its first piece and from its last counts as a turn (None: none). A path cut into
    pieces costs what it costs whole when each cut carries its heading at both sides.
    climb_m: height gained on the way (m).
    """
    if not (_number(airspeed_mps) and airspeed_mps > 0):
        raise PlanningError(f"airspeed {airspeed_mps!r} m/s must be a positive number")
    pts = np.asarray(points_enu, float)[:, :2]
    seg = np.diff(pts, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    keep = length > 1e-9
    seg, length = seg[keep], length[keep]
    zero = EnergyEstimate(aircraft, airspeed_mps, 0.0, 0.0, 0.0, 0.0, 0.0)
    climb_wh = aircraft.mass_kg * g * max(0.0, climb_m) / aircraft.climb_efficiency / J_PER_WH
    if len(seg) == 0:
        return replace(zero, climb_wh=climb_wh)
    course = np.arctan2(seg[:, 1], seg[:, 0])
    vg = wind_mod.ground_speed_mps(airspeed_mps, wind_ne_mps, course)
    if np.any(vg <= 0.0):
        raise PlanningError(
            f"a wind of {math.hypot(*wind_ne_mps):.1f} m/s stops the aircraft at {airspeed_mps:g} m/s"
        )
    time_s = float(np.sum(length / vg))
    level_wh = aircraft.level_power_w(airspeed_mps) * time_s / J_PER_WH

    # the entry and exit headings as pieces of no length at the speed of the piece beside them
    if start_heading_rad is not None:
        course, vg = np.concatenate([[start_heading_rad], course]), np.concatenate([vg[:1], vg])
    if end_heading_rad is not None:
        course, vg = np.concatenate([course, [end_heading_rad]]), np.concatenate([vg, vg[-1:]])
    turn_rad = np.abs(np.angle(np.exp(1j * np.diff(course))))
    vg_corner = (vg[:-1] + vg[1:]) / 2.0  # the ground speed at a corner: the mean of its two pieces
    tan_bank = np.minimum(
        airspeed_mps * vg_corner / (g * turn_radius_m), math.tan(math.radians(max_bank_deg))
    )
    turn_j = float(np.sum(aircraft.turn_j_per_rad(airspeed_mps, np.arctan(tan_bank)) * turn_rad))
    return EnergyEstimate(
        aircraft, airspeed_mps, time_s, float(length.sum()), level_wh, turn_j / J_PER_WH, climb_wh
    )


def plan_wind_ne(plan: SurveyPlan) -> tuple[float, float]:
    """The steady wind (north, east; m/s) the plan assumes: its forecast's, or none."""
    wind = plan.scenario.wind
    return (0.0, 0.0) if wind is None else (wind.north_mps, wind.east_mps)


def plan_estimate(plan: SurveyPlan, aircraft: Aircraft) -> EnergyEstimate:
    """The estimate for a planned mission: its path from the start over home, the way home from the
    last run-out, and with NAV_TAKEOFF the climb from the ground to the survey altitude."""
    s = plan.scenario
    home_xy = np.asarray(plan.field.to_enu(plan.home[0], plan.home[1]), float)
    start = plan.layout.start_state if plan.layout is not None else (*home_xy, math.pi / 2.0)
    return path_estimate(
        np.vstack([plan.path, home_xy[None, :]]),
        aircraft,
        s.airspeed_mps,
        plan.turn_radius_m,
        s.max_bank_deg,
        plan_wind_ne(plan),
        start_heading_rad=start[2],
        climb_m=plan.coverage.altitude_m if s.takeoff else 0.0,
    )
