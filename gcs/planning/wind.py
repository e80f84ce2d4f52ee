"""A wind forecast and what it does to a survey plan (pure maths, no I/O).

A forecast is a steady horizontal wind (north, east; m/s, the way the air moves, NED like
``cropwing fly --wind``) with margins for its error: the wind flown may be up to ``speed_margin_mps``
stronger and blow up to ``direction_margin_deg`` either side of the forecast. Every figure here is for
the worst wind in that set, so a plan made for the forecast holds when the forecast is that wrong.

The recipe (derived in the wind-guidance spec, sections 3 and 4):

- turn radius: ground-fixed arcs need the most bank downwind, tan(phi) = Vg^2 / (g R) with
  Vg = Va + W, so R = (Va + W + margin)^2 / (g tan(phi_max - BANK_MARGIN_DEG));
- crab: a lane crossed by a wind component w_perp is flown with the nose beta = asin(w_perp / Va)
  off the track, and the body-fixed footprint (w across, l along, a frame every d) turns with it; the
  strip seen by >= N frames is then W_N = w cos(beta) + l sin(beta) - N d sin(2 beta);
- trigger distance: shortened (never lengthened) until the crab costs no swath, W_N >= w, as far as
  the camera's minimum interval at the fastest ground speed allows;
- lane spacing: W_N - (the planned sidelap width) - H tan(ROLL_MARGIN_DEG), so the requested
  sidelap still holds at the worst crab and a small roll at the shot; the outer lanes keep the whole
  H tan(ROLL_MARGIN_DEG) beyond the field's edge (the swath lanes are counted with is
  W_N - 2 H tan(ROLL_MARGIN_DEG)), since no neighbour's sidelap backs them up there;
- lane ends: each lane is photographed (w/2) tan(beta) + H tan(ROLL_MARGIN_DEG) further at both
  ends, since a crabbed footprint leaves the field's corners at the lane ends and the last shot of a
  lane falls up to a trigger distance before its end;
- lead-in: long enough for the vector-field guidance to converge from a turn's overshoot;
- turbulence (the forecast's MIL-F-8785C level, as ``cropwing fly --turbulence``): the trigger
  distance divided by GUST_TRIGGER_DIVISOR. Gusts pitch and roll the body-fixed camera at the
  shots (moderate: pitch 7.2 +- 7.8 deg, roll p90 8.6 deg at 100 m, 8 m/s of wind), and on a
  crabbed lane a pitch moves the footprint across the track too: the same flight's shots re-projected
  level covered 100 % against 92.5 % as flown. More frames per point cost no flight time: halving the
  distance took the TRMPC's and LQR's 8 m/s moderate flights from 95.5-99.3 % to 98.6-100 %
  (seeds 1-3, 8 directions, benchmarks/wind_matrix.py). Lane spacing is left as it is, but for a
  calm forecast of GUSTY_TURBULENCE, which is planned as a 0 m/s forecast with its margins.

Bearings are compass bearings (degrees clockwise from north); a lane is flown both ways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.constants import g

from gcs.planning.errors import PlanningError

#: forecast error the plan is made to survive, by default (m/s, degrees either side)
SPEED_MARGIN_MPS = 2.0
DIRECTION_MARGIN_DEG = 30.0
#: bank (deg) kept in reserve below the scenario's limit for the guidance to correct with
BANK_MARGIN_DEG = 5.0
#: roll (deg) at a shot that the lane spacing absorbs (turbulence on the lanes)
ROLL_MARGIN_DEG = 2.0
#: the vector field the lead-in is sized for: the autopilot's defaults GUID_CHI_INF (deg) and
#: GUID_K_PATH (1/m); its cross-track error decays as exp(-(2/pi) chi_inf k s) per metre flown
GUIDANCE_CHI_INF_DEG = 60.0
GUIDANCE_K_PATH_PER_M = 0.08
#: cross-track error (m) a lane is entered with after a turn, and what counts as converged (m)
ENTRY_ERROR_M = 10.0
CONVERGED_ERROR_M = 0.5
#: headway (m/s) the aircraft must keep into the strongest wind of the forecast
MIN_HEADWAY_MPS = 2.0
#: crab angles sampled between 0 and the largest (the swath is not monotonic in the crab for every sensor)
CRAB_SAMPLES = 64
#: by how much the trigger distance is divided in each forecast turbulence level: measured on the
#: paper's field, light /2 took a still-air plan flown in light turbulence from 93.0-95.1 % to
#: 98.7-98.9 %, moderate /2 the 8 m/s plans from 95.5-99.3 % to 98.5-100 % (/3 gains a still-air plan
#: in moderate turbulence 2 points more, at 1.5 times the photos); severe is not measured
GUST_TRIGGER_DIVISOR = {"none": 1, "light": 2, "moderate": 2, "severe": 3}
#: turbulence a calm forecast is planned for as a forecast of 0 m/s with its error margins
#: (planner._design): moderate took the paper's field from 93.0-95.6 % to 98.6-100 % and lane CTE RMS
#: from 0.86-0.97 m to 0.08-0.17 m (seeds 1-3), at 1.85 times the flight time; light stays with the
#: still-air plan (98.7-98.8 % in its time; the margins' plan covered 99.7-100 %)
GUSTY_TURBULENCE = frozenset({"moderate", "severe"})


@dataclass(frozen=True)
class WindForecast:
    """Steady wind (north, east; m/s, where the air moves to), the forecast's error margins and its
    turbulence level (a key of GUST_TRIGGER_DIVISOR)."""

    north_mps: float
    east_mps: float
    speed_margin_mps: float = SPEED_MARGIN_MPS
    direction_margin_deg: float = DIRECTION_MARGIN_DEG
    turbulence: str = "none"

    def __post_init__(self):
        if self.turbulence not in GUST_TRIGGER_DIVISOR:
            raise PlanningError(
                f"wind turbulence {self.turbulence!r} is not one of {', '.join(GUST_TRIGGER_DIVISOR)}"
            )
        for name in ("north_mps", "east_mps", "speed_margin_mps", "direction_margin_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise PlanningError(f"wind {name} {value!r} is not a finite number")
        if self.speed_margin_mps < 0:
            raise PlanningError(f"wind speed margin {self.speed_margin_mps!r} m/s must be >= 0")
        if not 0.0 <= self.direction_margin_deg <= 180.0:
            raise PlanningError(
                f"wind direction margin {self.direction_margin_deg!r} deg is outside [0, 180]"
            )

    @classmethod
    def blowing_from(cls, speed_mps: float, from_deg: float, **margins) -> WindForecast:
        """A forecast as weather services give it: ``speed_mps`` blowing FROM ``from_deg`` (true)."""
        if not (math.isfinite(speed_mps) and speed_mps >= 0):
            raise PlanningError(f"wind speed {speed_mps!r} m/s must be >= 0")
        if not math.isfinite(from_deg):
            raise PlanningError(f"wind direction {from_deg!r} deg is not a number")
        to = math.radians(from_deg + 180.0)
        return cls(speed_mps * math.cos(to), speed_mps * math.sin(to), **margins)

    @property
    def speed_mps(self) -> float:
        return math.hypot(self.north_mps, self.east_mps)

    @property
    def from_deg(self) -> float:
        """Where the wind blows from (deg clockwise from north, [0, 360))."""
        return math.degrees(math.atan2(-self.east_mps, -self.north_mps)) % 360.0

    @property
    def design_speed_mps(self) -> float:
        """The strongest wind the plan is made for (m/s)."""
        return self.speed_mps + self.speed_margin_mps

    def check(self, airspeed_mps: float, max_bank_deg: float) -> None:
        """PlanningError when no plan can hold this wind with this aircraft."""
        if self.design_speed_mps + MIN_HEADWAY_MPS > airspeed_mps:
            raise PlanningError(
                f"wind {self.speed_mps:.1f} m/s + {self.speed_margin_mps:g} m/s margin leaves less than "
                f"{MIN_HEADWAY_MPS:g} m/s of headway at airspeed {airspeed_mps:g} m/s; the aircraft could "
                "not hold its lanes (fly another day, or a faster airspeed_mps)"
            )
        if max_bank_deg <= BANK_MARGIN_DEG:
            raise PlanningError(
                f"max_bank_deg {max_bank_deg:g} leaves no bank to turn with in wind "
                f"(the plan keeps {BANK_MARGIN_DEG:g} deg in reserve)"
            )

    def as_dict(self) -> dict:
        return {
            "north_mps": round(self.north_mps, 3),
            "east_mps": round(self.east_mps, 3),
            "speed_mps": round(self.speed_mps, 3),
            "from_deg": round(self.from_deg, 2) % 360.0,
            "speed_margin_mps": self.speed_margin_mps,
            "direction_margin_deg": self.direction_margin_deg,
            "turbulence": self.turbulence,
        }


def turn_radius_m(airspeed_mps: float, wind: WindForecast, max_bank_deg: float) -> float:
    """Ground-track radius (m) a turn can hold at the bank limit less BANK_MARGIN_DEG in the strongest
    wind of the forecast (the downwind part of the arc is the steepest)."""
    bank = math.radians(max_bank_deg - BANK_MARGIN_DEG)
    return (airspeed_mps + wind.design_speed_mps) ** 2 / (g * math.tan(bank))


def _to_deg(wind: WindForecast) -> float:
    """Where the forecast wind blows to (deg clockwise from north)."""
    return math.degrees(math.atan2(wind.east_mps, wind.north_mps))


def cross_wind_mps(wind: WindForecast, bearing_deg: float) -> float:
    """Largest wind component (m/s) across a lane of ``bearing_deg`` over the forecast's error set."""
    if wind.speed_mps == 0.0:
        return wind.speed_margin_mps
    # |sin| of the angle between wind and lane is largest at the directions nearest the perpendicular
    off = math.radians((_to_deg(wind) - bearing_deg - 90.0) % 180.0)
    to_perpendicular = min(off, math.pi - off)
    nearest = max(0.0, to_perpendicular - math.radians(wind.direction_margin_deg))
    return wind.design_speed_mps * math.cos(nearest)


def crab_deg(airspeed_mps: float, wind: WindForecast, bearing_deg: float) -> float:
    """Largest crab angle (deg) on a lane of ``bearing_deg``: asin(w_perp / Va)."""
    return math.degrees(math.asin(min(1.0, cross_wind_mps(wind, bearing_deg) / airspeed_mps)))


def lane_ground_speed_max_mps(airspeed_mps: float, wind: WindForecast, bearing_deg: float) -> float:
    """Fastest ground speed (m/s) on a lane of ``bearing_deg`` flown either way, over the error set:
    sqrt(Va^2 - w_perp^2) + |w_along|."""
    if wind.speed_mps == 0.0:
        return airspeed_mps + wind.speed_margin_mps
    spread = math.radians(wind.direction_margin_deg)
    rel = math.radians(_to_deg(wind) - bearing_deg) + np.linspace(-spread, spread, 241)
    w = wind.design_speed_mps
    along, across = w * np.abs(np.cos(rel)), w * np.sin(rel)
    return float(np.max(np.sqrt(airspeed_mps**2 - across**2) + along))


def ground_speed_mps(airspeed_mps: float, wind_ne: tuple[float, float], course_rad: np.ndarray) -> np.ndarray:
    """Ground speed (m/s) along ground courses (rad, counter-clockwise from east, ENU) in a steady
    wind (north, east m/s) at airspeed ``airspeed_mps``: w_along + sqrt(Va^2 - w_perp^2)."""
    wn, we = wind_ne
    along = we * np.cos(course_rad) + wn * np.sin(course_rad)
    across = -we * np.sin(course_rad) + wn * np.cos(course_rad)
    return along + np.sqrt(np.maximum(airspeed_mps**2 - across**2, 0.0))


def path_time_s(path_enu: np.ndarray, airspeed_mps: float, wind: WindForecast) -> float:
    """Time (s) to fly an ENU polyline (m) in the forecast wind (no margins) at ``airspeed_mps``."""
    seg = np.diff(np.asarray(path_enu, float), axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    course = np.arctan2(seg[:, 1], seg[:, 0])
    vg = ground_speed_mps(airspeed_mps, (wind.north_mps, wind.east_mps), course)
    return float(np.sum(length / vg))


def multiplicity(front_overlap: float) -> int:
    """Frames along a lane that see each point of it with front overlap ``front_overlap`` (a fraction)."""
    return max(1, math.floor(1.0 / (1.0 - front_overlap) + 1e-9))


def covered_strip_m(
    side_m: float, front_m: float, trigger_m: float, crab_max_deg: float, frames: int
) -> float:
    """Width (m) of the strip along a lane seen by >= ``frames`` frames at every crab angle up to
    ``crab_max_deg``: min over beta of w cos(beta) + l sin(beta) - N d sin(2 beta), and never more
    than the footprint's width (the plan does not count on a crab)."""
    beta = np.radians(np.linspace(0.0, crab_max_deg, CRAB_SAMPLES))
    strip = side_m * np.cos(beta) + front_m * np.sin(beta) - frames * trigger_m * np.sin(2 * beta)
    return float(min(side_m, strip.min()))


def crab_trigger_m(
    side_m: float, front_m: float, trigger_m: float, crab_max_deg: float, frames: int
) -> float:
    """The longest trigger distance (m), at most ``trigger_m``, at which the crab costs no swath
    (W_N >= w at every crab up to ``crab_max_deg``)."""
    if crab_max_deg <= 0.0:
        return trigger_m
    beta = np.radians(np.linspace(0.0, crab_max_deg, CRAB_SAMPLES)[1:])
    gain = side_m * np.cos(beta) + front_m * np.sin(beta) - side_m
    return float(min(trigger_m, np.min(gain / (frames * np.sin(2 * beta)))))


def gust_trigger_m(geometry: LaneGeometry, turbulence: str, min_interval_s: float) -> LaneGeometry:
    """``geometry`` with its trigger distance divided by GUST_TRIGGER_DIVISOR[turbulence], no
    shorter than the camera's minimum interval at the lanes' fastest ground speed allows."""
    divisor = GUST_TRIGGER_DIVISOR[turbulence]
    if divisor == 1:
        return geometry
    shortest = min(geometry.trigger_m, min_interval_s * geometry.ground_speed_max_mps)
    return replace(geometry, trigger_m=max(geometry.trigger_m / divisor, shortest))


def lead_in_m() -> float:
    """Distance (m) the vector field needs to bring ENTRY_ERROR_M of cross-track error down to
    CONVERGED_ERROR_M: ln(e0 / e_tol) / ((2/pi) chi_inf k)."""
    rate = (2.0 / math.pi) * math.radians(GUIDANCE_CHI_INF_DEG) * GUIDANCE_K_PATH_PER_M
    return math.log(ENTRY_ERROR_M / CONVERGED_ERROR_M) / rate


@dataclass(frozen=True)
class LaneGeometry:
    """Lane spacing, usable swath and trigger distance (m) for one lane bearing in the forecast.

    crab_deg: the largest crab on these lanes; ground_speed_max_mps: the fastest ground speed on them;
    end_margin_m: how much further than the field each lane is flown and photographed at both ends;
    edge_swath_m: the swath lanes are counted with, so the outer ones reach the field's edges.
    """

    spacing_m: float
    swath_m: float
    trigger_m: float
    crab_deg: float
    ground_speed_max_mps: float
    end_margin_m: float = 0.0
    edge_swath_m: float | None = None

    @property
    def count_swath_m(self) -> float:
        return self.swath_m if self.edge_swath_m is None else self.edge_swath_m


def lane_geometry(
    wind: WindForecast,
    bearing_deg: float,
    airspeed_mps: float,
    altitude_m: float,
    footprint_m: tuple[float, float],
    overlaps: tuple[float, float],
    trigger_m: float,
    min_interval_s: float,
) -> LaneGeometry:
    """The recipe of the module docstring for lanes of ``bearing_deg``.

    footprint_m: (across, along) the lane; overlaps: (side, front) fractions; trigger_m: the trigger
    distance the front overlap asks for; min_interval_s: the camera's shortest time between shots.
    """
    side, front = footprint_m
    side_overlap, front_overlap = overlaps
    crab = crab_deg(airspeed_mps, wind, bearing_deg)
    vg_max = lane_ground_speed_max_mps(airspeed_mps, wind, bearing_deg)
    frames = multiplicity(front_overlap)
    trigger = crab_trigger_m(side, front, trigger_m, crab, frames)
    # the camera cannot fire faster than its minimum interval at the fastest ground speed
    trigger = min(trigger_m, max(trigger, min_interval_s * vg_max))
    roll = altitude_m * math.tan(math.radians(ROLL_MARGIN_DEG))
    strip = covered_strip_m(side, front, trigger, crab, frames)
    swath = strip - roll
    spacing = swath - side_overlap * side
    if spacing <= 0.05 * side:
        raise PlanningError(
            f"a {crab:.0f} deg crab leaves no lane spacing for this sensor at {altitude_m:g} m "
            "(less side overlap, a lower front overlap or lanes along the wind: --angle wind)"
        )
    end_margin = 0.5 * side * math.tan(math.radians(crab)) + roll
    return LaneGeometry(spacing, swath, trigger, crab, vg_max, end_margin, swath - roll)
