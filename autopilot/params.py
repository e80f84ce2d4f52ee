"""The autopilot's parameters: every tunable with a name, a default, a range and a unit.

A pure store: set() enforces type and range and says why a value is refused; load()/dump() read and
write the persisted text file (one ``NAME VALUE`` line each, the format MAVProxy's ``param load``
reads). The PARAM_* wire protocol lives in :mod:`autopilot.mavlink.params`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.registry import BACKENDS, CONTROLLERS, VARIANTS, WEIGHTS
from autopilot.guidance import LAWS
from autopilot.restart import RESTART_MODES


@dataclass(frozen=True, slots=True)
class ParamSpec:
    name: str
    default: float
    low: float
    high: float
    is_int: bool
    doc: str


def _f(name, default, low, high, doc):
    return ParamSpec(name, float(default), float(low), float(high), False, doc)


def _i(name, default, low, high, doc):
    return ParamSpec(name, float(default), float(low), float(high), True, doc)


#: Every tunable of the flight software. Angles that a human sets are in degrees here (the edge);
#: the autopilot converts them to radians where it reads them.
SPECS: tuple[ParamSpec, ...] = (
    _i("CTRL_TYPE", 0, 0, len(CONTROLLERS) - 1, f"controller: {CONTROLLERS.describe()}"),
    _i("CTRL_VARIANT", 0, 0, len(VARIANTS) - 1, f"TRMPC variant: {VARIANTS.describe()}"),
    _i("CTRL_BACKEND", 0, 0, len(BACKENDS) - 1, f"TRMPC QP backend: {BACKENDS.describe()}"),
    _i("CTRL_WEIGHTS", 0, 0, len(WEIGHTS) - 1, f"design weight set: {WEIGHTS.describe()}"),
    _f("AIRSPEED_CRUISE", 13.5, 9.0, 25.0, "cruise airspeed reference (m/s)"),
    _f("AIRSPEED_MIN", 10.0, 8.0, 20.0, "lowest airspeed a DO_CHANGE_SPEED may ask (m/s)"),
    _f("AIRSPEED_MAX", 20.0, 10.0, 30.0, "highest airspeed a DO_CHANGE_SPEED may ask (m/s)"),
    _f("WP_RADIUS", 10.0, 1.0, 200.0, "waypoint acceptance radius when an item gives none (m)"),
    _f("WP_LOITER_RAD", 60.0, 20.0, 500.0, "loiter radius for LOITER, RTL and loiter items (m)"),
    _f("RTL_ALT", 100.0, 10.0, 1000.0, "altitude above home for RTL (m)"),
    _f("TKOFF_ALT", 100.0, 10.0, 1000.0, "altitude above home that completes a take-off (m)"),
    # take-off and landing (autopilot/navigator/commands/takeoff.py, autopilot/navigator/landing.py),
    # with ArduPlane's names where it has them
    _f("TKOFF_LVL_PITCH", 15.0, 0.0, 30.0, "climb-out pitch of a take-off whose item gives none (deg)"),
    _f("TKOFF_THR_MINSPD", 10.0, 0.0, 30.0, "ground speed at which a launch counts as made (m/s)"),
    _f("LAND_ARSPD", 13.0, 9.0, 25.0, "airspeed reference of a landing approach (m/s)"),
    _f("LAND_SLOPE", 5.0, 2.0, 15.0, "glide slope of a landing with no approach leg before it (deg)"),
    _f("LAND_APPROACH_ALT", 30.0, 5.0, 300.0, "height an RTL landing loiters down to before its final (m)"),
    _f("LAND_FLARE_ALT", 1.0, 0.5, 10.0, "height above the land point at which the flare begins (m)"),
    _f("LAND_FLARE_SINK", 0.5, 0.1, 2.0, "sink rate the flare's altitude reference descends at (m/s)"),
    _f("LAND_PITCH_DEG", 4.0, -5.0, 15.0, "pitch held in the flare (deg)"),
    _f("LAND_DISARMDELAY", 3.0, 0.0, 60.0, "time at rest after touchdown before the auto-disarm (s)"),
    _f(
        "HOME_AGL",
        100.0,
        0.0,
        1000.0,
        "height above ground of the aircraft at its first fix (m); "
        "home altitude = first fix altitude - HOME_AGL",
    ),
    _f("GUID_PERIOD", 0.05, 0.05, 1.0, "guidance period (s), a multiple of the 0.05 s board tick"),
    # the field's convergence rate (about V chi_inf 2/pi k_path, or V k_orbit / R) must stay below
    # the course loop's bandwidth (about 1 rad/s for the mh850 design), else it limit-cycles
    _f("GUID_CHI_INF", 60.0, 10.0, 90.0, "vector field: course offset far from the path (deg)"),
    _f("GUID_K_PATH", 0.08, 0.001, 1.0, "vector field: path gain (1/m)"),
    _f("GUID_K_ORBIT", 2.0, 0.05, 10.0, "vector field: orbit gain (-)"),
    # 1.5 was set when the mh850 design's roll loop held about 2/3 of a commanded bank; the designs
    # made at the flown condition hold it (30 deg asked, 29.9 held), so 1.5 now over-asks a turn's
    # bank into the 35 deg roll limit (part of the vector field's ringing; npfg asks 1:1)
    _f("GUID_FF_GAIN", 1.5, 0.0, 3.0, "scale of the roll feed-forward on turns and orbits (-)"),
    _f("GUID_LEAD", 0.5, 0.0, 10.0, "time ahead at which turns are anticipated (s)"),
    _f("GUID_RATE_FF", 0.5, 0.0, 1.5, "scale of the field's course-rate feed-forward (-)"),
    # npfg by default (issue 10: the vector field rang in the turns and overshot in wind); 0 flies
    # the law the vehicle was built with (the vector field unless a test builds another)
    _i(
        "GUID_LAW",
        LAWS.code("npfg"),
        0,
        len(LAWS) - 1,
        f"guidance law: {LAWS.describe()} (0: the one built in)",
    ),
    _f("GUID_FF_ROLL_MAX", 35.0, 5.0, 60.0, "wind_field: largest roll feed-forward a turn may ask (deg)"),
    # npfg: the convergence rate pi / (T zeta) must stay below the course loop's bandwidth (about
    # 1.4 rad/s for the mh850 design at 13.5 m/s); T zeta V_g is the track-error bound
    _f("GUID_NPFG_T", 6.0, 2.0, 30.0, "npfg: period T (s)"),
    _f("GUID_NPFG_ZETA", 0.7, 0.3, 1.5, "npfg: damping ratio (-)"),
    _f("GUID_NPFG_RATE", 1.0, 0.0, 1.5, "npfg: scale of the bearing-rate roll feed-forward (-)"),
    _f("GUID_NPFG_LEAD", 0.25, 0.0, 3.0, "npfg: time ahead at which the path's curvature is read (s)"),
    _f("GUID_NPFG_RAMP", 0.5, 0.1, 5.0, "npfg: time over which a turn's bank is ramped in or out (s)"),
    _f("GUID_BANK_MAX", 31.0, 5.0, 60.0, "npfg: largest roll a path may ask, the plan's bank + 1 (deg)"),
    _f("GUID_BANK_HARD", 35.0, 5.0, 60.0, "npfg: largest roll for a path that needs more than that (deg)"),
    _f("GUID_GSPD_MIN", 5.0, 0.0, 15.0, "ground speed the airspeed is raised to keep, 0: off (m/s)"),
    _f("CAM_TRIGG_DIST", 0.0, 0.0, 1000.0, "camera trigger distance until a mission item sets one (m)"),
    _i("FS_GCS_ENABL", 1, 0, 1, "1: GCS heartbeat-loss failsafe on"),
    _f("FS_GCS_TIMEOUT", 5.0, 1.0, 120.0, "GCS heartbeat-loss timeout (s, wall clock)"),
    _i("FS_GCS_ACTION", 1, 0, 2, "GCS loss action: 0 none, 1 RTL, 2 LOITER"),
    # a restarted autopilot (kill, watchdog) whose flight file says it was armed, on a plant that says
    # the aircraft is airborne, arms again at once and flies on in this mode (autopilot/restart.py)
    _i(
        "RESTART_MODE",
        0,
        0,
        len(RESTART_MODES) - 1,
        "mode an aircraft flying when the autopilot restarted comes back in: "
        + ", ".join(f"{code} {mode.name}" for code, mode in RESTART_MODES.items())
        + " (AUTO resumes the mission at its current item)",
    ),
    _f("FS_SIM_TIMEOUT", 2.0, 0.2, 60.0, "plant-link silence that counts as lost (s, wall clock)"),
    _f("EST_NOISE_POS", 0.0, 0.0, 10.0, "estimator: position noise standard deviation (m)"),
    _f("EST_NOISE_VEL", 0.0, 0.0, 5.0, "estimator: velocity noise standard deviation (m/s)"),
    _f("EST_NOISE_ATT", 0.0, 0.0, 5.0, "estimator: attitude noise standard deviation (deg)"),
    _f("EST_WIND_TAU", 5.0, 0.5, 120.0, "estimator: wind estimate time constant (s)"),
    _f("SR_WALL_MAX", 50.0, 0.0, 1000.0, "cap on each stream's wall-clock rate per link (Hz, 0 none)"),
    # the battery monitor (autopilot/battery.py), with ArduPilot's names; defaults for the MH850's
    # 4S 4300 mAh pack (sim/airframes/mh850.toml): 3.5 V and 3.3 V per cell, 20 % and 10 % left
    _f("BATT_CAPACITY", 4300.0, 0.0, 1.0e6, "battery capacity (mAh; 0: the power module's remaining)"),
    _f("BATT_LOW_VOLT", 14.0, 0.0, 100.0, "voltage below which the battery is low (V, 0 off)"),
    _f("BATT_LOW_MAH", 860.0, 0.0, 1.0e6, "remaining charge below which the battery is low (mAh, 0 off)"),
    _f("BATT_CRT_VOLT", 13.2, 0.0, 100.0, "voltage below which the battery is critical (V, 0 off)"),
    _f("BATT_CRT_MAH", 430.0, 0.0, 1.0e6, "remaining charge below which it is critical (mAh, 0 off)"),
    _f("BATT_LOW_TIMER", 10.0, 0.0, 120.0, "time the voltage must stay below a threshold to count (s)"),
    _i(
        "BATT_FS_LOW_ACT",
        1,
        0,
        3,
        "low-battery action: 0 none, 1 RTL (and land at home), 2 land, 3 terminate",
    ),
    _i(
        "BATT_FS_CRT_ACT",
        2,
        0,
        3,
        "critical-battery action: 0 none, 1 RTL, 2 land (at home if close), 3 terminate",
    ),
    _i("RTL_AUTOLAND", 0, 0, 1, "1: every RTL lands at home (a battery failsafe's RTL always does)"),
    # the plant's ground is flat at home altitude: an armed aircraft at rest this low, other than after
    # a landing or before a launch, has hit it
    _f("CRASH_AGL", 0.5, 0.0, 10.0, "height above home at or below which an armed aircraft has crashed (m)"),
    # envelope protection (autopilot/envelope.py), above the mission: airspeed > height > bank > path
    _f("ENV_SPD_MIN", 9.0, 5.0, 20.0, "envelope: airspeed below which it recovers speed first (m/s)"),
    _f("ENV_ROLL_MAX", 45.0, 20.0, 70.0, "envelope: bank above which the aircraft is rolled level (deg)"),
    _f("ENV_HGT_MIN", 30.0, 0.0, 500.0, "envelope: minimum height above home outside landing (m, 0 off)"),
    _f("ENV_HGT_MARGIN", 10.0, 1.0, 100.0, "envelope: climb above ENV_HGT_MIN, floor of the mission (m)"),
    # the geofence (autopilot/fence.py, autopilot/fence_guard.py), with ArduPlane's names and defaults;
    # off until enabled, so a vehicle without a fence flies as before
    _i("FENCE_ENABLE", 0, 0, 1, "1: the geofence is checked and its breach action taken"),
    _i(
        "FENCE_TYPE",
        4,
        0,
        15,
        "fence checks (bits): 1 max altitude, 2 circle around home, 4 uploaded zones, 8 min altitude",
    ),
    _i(
        "FENCE_ACTION",
        1,
        0,
        7,
        "fence breach action (ArduPlane's): 0 report only, 1 RTL, 2-5 report only (Copter and Rover "
        "actions), 6 or 7 GUIDED to the return point (autopilot/fence_guard.py)",
    ),
    _i("FENCE_RET_RALLY", 0, 0, 1, "1: a GUIDED fence return flies to the nearest rally point instead"),
    _f(
        "FENCE_RET_ALT",
        0.0,
        0.0,
        1000.0,
        "altitude above home of a GUIDED fence return (m; 0: half way between FENCE_ALT_MIN and _MAX)",
    ),
    _f("FENCE_ALT_MAX", 100.0, 10.0, 1000.0, "fence: maximum altitude above home (m, FENCE_TYPE bit 1)"),
    _f("FENCE_ALT_MIN", -10.0, -100.0, 100.0, "fence: minimum altitude above home (m, FENCE_TYPE bit 8)"),
    _f("FENCE_RADIUS", 300.0, 30.0, 10000.0, "fence: radius of the circle around home (m, FENCE_TYPE bit 2)"),
)

#: PID gain parameters -> PidGains field (autopilot.control.artifact); defaults come from the design
#: artifact at start-up, so they are built by :func:`pid_specs`.
PID_GAIN_PARAMS = {
    "PID_KP_CRS": "kp_course",
    "PID_KI_CRS": "ki_course",
    "PID_KP_CRS_PID": "kp_course_pid",
    "PID_KI_CRS_PID": "ki_course_pid",
    "PID_KP_ROLL": "kp_roll",
    "PID_KD_ROLL": "kd_roll",
    "PID_KV_SLIP": "kv_slip",
    "PID_KP_PITCH": "kp_pitch",
    "PID_KD_PITCH": "kd_pitch",
    "PID_KP_ALT": "kp_alt",
    "PID_KI_ALT": "ki_alt",
    "PID_KP_SPD": "kp_speed",
    "PID_KI_SPD": "ki_speed",
}
CONTROL_PARAMS = frozenset({"CTRL_TYPE", "CTRL_VARIANT", "CTRL_BACKEND", "CTRL_WEIGHTS", *PID_GAIN_PARAMS})


def pid_specs(defaults: dict[str, float]) -> tuple[ParamSpec, ...]:
    """Specs of the PID gains, ``defaults`` by PidGains field name (SI, rad); range 0..100x default."""
    out = []
    for name, attr in PID_GAIN_PARAMS.items():
        d = float(defaults[attr])
        hi = max(abs(d) * 100.0, 10.0)
        out.append(ParamSpec(name, d, -hi if d < 0 else 0.0, hi, False, f"PID gain {attr} (SI, rad)"))
    return tuple(out)


class ParamError(ValueError):
    """A refused parameter name or value; the message names it."""


class Params:
    """Current values of every parameter, by name."""

    def __init__(self, extra: tuple[ParamSpec, ...] = ()) -> None:
        self.specs = SPECS + tuple(extra)
        self._by_name = {s.name: s for s in self.specs}
        self._values = {s.name: s.default for s in self.specs}

    def names(self) -> list[str]:
        return [s.name for s in self.specs]

    def spec(self, name: str) -> ParamSpec:
        try:
            return self._by_name[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def set(self, name: str, value: float) -> float:
        """Set ``name`` to ``value`` within its range; returns the stored value."""
        spec = self.spec(name)
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(f"{name}: value {value!r} is not finite")
        if spec.is_int:
            if value != round(value):
                raise ParamError(f"{name}: value {value!r} is not an integer")
            value = float(round(value))
        if not spec.low <= value <= spec.high:
            raise ParamError(f"{name}: value {value:g} outside [{spec.low:g}, {spec.high:g}]")
        self._values[name] = value
        return value

    def dump(self) -> str:
        """The persisted file text."""
        lines = []
        for s in self.specs:
            v = self._values[s.name]
            lines.append(f"{s.name} {int(v) if s.is_int else repr(v)}")
        return "\n".join(lines) + "\n"

    def load(self, text: str) -> list[str]:
        """Apply a file's values; returns one message per refused line (the others still apply)."""
        problems = []
        for number, raw in enumerate(text.splitlines(), 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            fields = line.replace(",", " ").split()
            if len(fields) != 2:
                problems.append(f"line {number}: expected NAME VALUE, got {raw!r}")
                continue
            try:
                self.set(fields[0], float(fields[1]))
            except ValueError as exc:
                problems.append(f"line {number}: {exc}")
        return problems
