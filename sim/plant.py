"""The in-process plant: airframe + wind + disturbance + parameter spread + sensors, stepped at 0.01 s.

```
plant = Plant(load_airframe("mh850"), PlantConfig(seed=1))
plant.step(elevon_right_rad, elevon_left_rad, throttle, duration=0.05)   # whole 0.01 s steps
plant.truth     # Truth: ground truth after the step
plant.sensors   # Sensors: the sample taken at the end of the last step (what HIL_SENSOR/HIL_GPS carry)
```

The aircraft starts airborne at trim (of the nominal airframe, at the initial airspeed and the ISA
density of home altitude + ``altitude``), ``altitude`` metres above ``home``, flying along
``heading_rad``, with the surfaces and throttle at their trim values; or, with ``start="ground"``, at
rest on its belly at home, level, on ``heading_rad``, surfaces neutral and throttle off. The ground
(sim/ground.py) is flat at home altitude: a touchdown within its limits is a landing (the belly slides
to rest on the friction), beyond them a crash. Resting, the state is held exactly until the forces on
it overcome static friction or lift it, or the launcher fires (armed, throttle up: see
:meth:`Plant.step`). All randomness comes from
``seed`` through independent streams (spread, turbulence, disturbance, sensor noise), so one seed gives
one trajectory and one byte-identical sensor stream whatever else is switched on.

The battery (sim/battery.py, the airframe's ``[battery]`` table; ``battery_mah`` overrides its
capacity) is stepped with the physics: after each integration chunk the pack delivers the power that
chunk's final thrust, airspeed and density ask for, over the chunk's time (deterministic: no clock).
A flat pack (used up, or below its cutoff voltage) gives the motor nothing: the throttle command is
held at zero from then on. An airframe without a ``[battery]`` table has no energy model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim import dynamics as dyn
from sim.airframe import P_MASS, Airframe
from sim.battery import Battery, BatteryReading
from sim.geo import LocalFrame
from sim.ground import CAUSES, N_CONTACT, GroundModel, Launcher, stall_speed
from sim.observe import (
    T_ALT,
    T_COURSE,
    T_LAT,
    T_LON,
    T_PHI,
    T_PSI,
    T_SIZE,
    T_THETA,
    T_UR,
    T_VD,
    T_VE,
    T_VN,
    T_VR,
    T_WR,
    truth_values,
)
from sim.sensors import SensorModel, Sensors
from sim.trim import trim

DT = 0.01  # physics step (s), the paper's plant sample time
STEP_USEC = 10_000
DISTURBANCE_PERIOD_STEPS = 10  # the paper's additive disturbance enters once per TRMPC period (0.1 s)
# the paper's additive disturbance bounds (Sec. IV): lon [u, alpha, theta, q, h], lat [v, p, r, phi]
W_LONG = (1e-2, 1e-6, 1e-6, 1e-6, 1e-3)
W_LAT = (1e-2, 1e-6, 1e-6, 1e-6)
KNOT = 0.514444
#: MIL-F-8785C wind speed at 20 ft (m/s) per turbulence severity
TURBULENCE_W20 = {"none": 0.0, "light": 15 * KNOT, "moderate": 30 * KNOT, "severe": 45 * KNOT}


#: where a plant starts: airborne at trim, or at rest on the ground at home
START_CHOICES = ("air", "ground")
#: below these speeds (m/s, rad/s) a plant touching the ground has come to rest
REST_SPEED_MPS = 0.05
REST_RATE_RADPS = 0.05

#: decimals of a degree a home is given to (1e-9 deg: 0.1 mm), so a home that went through a plan
#: file or a planner's local frame and back is the same number the sim starts from
HOME_DECIMALS = 9


def _field_corner() -> tuple[float, float, float]:
    """The south-west corner of the paper's field: 100 m west and 75 m south of its centre, 130 m AMSL."""
    centre = LocalFrame(45 + 22 / 60 + 22.2 / 3600, 8 + 17 / 60 + 34.3 / 3600, 130.0)
    lat, lon, _ = centre.to_geodetic(-75.0, -100.0, 0.0)
    return (round(lat, HOME_DECIMALS), round(lon, HOME_DECIMALS), 130.0)


DEFAULT_HOME = _field_corner()


def paper_disturbance(x: np.ndarray, rng: np.random.Generator, wind_body=(0.0, 0.0, 0.0)) -> None:
    """The paper's additive disturbance, in place on the 13-state ``x``: uniform samples within W_long
    (u m/s, alpha, theta rad, q rad/s, h m) and W_lat (v m/s, p, r rad/s, phi rad) added to those states.

    u and alpha are the air-relative ones of the linear models (``wind_body``: wind + gust in body axes,
    m/s): u moves with alpha held, then alpha turns w; theta and phi enter through the Euler angles (the
    quaternion is rebuilt), h as -p_d.
    """
    du, dalpha, dtheta, dq, dh = (rng.uniform(-b, b) for b in W_LONG)
    dv, dp, dr, dphi = (rng.uniform(-b, b) for b in W_LAT)
    ur, wr = x[3] - wind_body[0], x[5] - wind_body[2]
    alpha = math.atan2(wr, ur)
    ur += du
    x[3] = ur + wind_body[0]
    x[5] = ur * math.tan(alpha + dalpha) + wind_body[2]
    x[4] += dv
    x[10] += dp
    x[11] += dq
    x[12] += dr
    x[2] -= dh
    phi, theta, psi = dyn.quat_to_euler(x[6], x[7], x[8], x[9])
    dyn.euler_to_quat(phi + dphi, theta + dtheta, psi, x[6:10])


@dataclass(frozen=True)
class PlantConfig:
    """Scenario settings. wind_ned m/s (the direction the air moves *to*, NED); turbulence one of
    none/light/moderate/severe (MIL-F-8785C low altitude); disturbance none/paper; spread: half-width of
    the uniform relative draw of initial airspeed, mass and inertia (0.1 = the paper's +-10 %); home
    (lat deg, lon deg, ground altitude m AMSL); heading rad from north; airspeed m/s; altitude m above home;
    turn_radius m: start in a steady coordinated turn of that radius (+ right; inf = straight and level);
    start: "air" (airborne at trim, as above) or "ground" (at rest on the belly at home); ground and
    launcher: the belly contact and the catapult (sim/ground.py); battery_mah: the pack's capacity
    (mAh) instead of the airframe's (None: the airframe's).
    """

    seed: int = 1
    wind_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: str = "none"
    disturbance: str = "none"
    spread: float = 0.0
    home: tuple[float, float, float] = DEFAULT_HOME
    heading_rad: float = 0.0
    airspeed: float = 13.5
    altitude: float = 100.0
    turn_radius: float = math.inf
    start: str = "air"
    ground: GroundModel = field(default_factory=GroundModel)
    launcher: Launcher = field(default_factory=Launcher)
    battery_mah: float | None = None

    def validate(self) -> None:
        """Raise ValueError naming the first bad setting."""
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        if len(self.wind_ned) != 3 or not all(math.isfinite(w) and abs(w) < 50 for w in self.wind_ned):
            raise ValueError(f"wind_ned must be three finite components below 50 m/s, got {self.wind_ned!r}")
        if self.turbulence not in TURBULENCE_W20:
            raise ValueError(
                f"turbulence must be one of {', '.join(TURBULENCE_W20)}, got {self.turbulence!r}"
            )
        if self.disturbance not in ("none", "paper"):
            raise ValueError(f"disturbance must be none or paper, got {self.disturbance!r}")
        if not (0.0 <= self.spread <= 0.5):
            raise ValueError(f"spread must be within 0..0.5, got {self.spread!r}")
        lat, lon, alt = self.home
        if not (-89.0 <= lat <= 89.0 and -180.0 <= lon <= 180.0 and -400.0 <= alt <= 9000.0):
            raise ValueError(f"home must be lat -89..89, lon -180..180, alt -400..9000 m, got {self.home!r}")
        if not math.isfinite(self.heading_rad):
            raise ValueError(f"heading_rad must be finite, got {self.heading_rad!r}")
        if not (1.0 < self.airspeed < 100.0):
            raise ValueError(f"airspeed must be within 1..100 m/s, got {self.airspeed!r}")
        if not (1.0 <= self.altitude <= 3000.0):
            raise ValueError(f"altitude must be within 1..3000 m above home, got {self.altitude!r}")
        if self.start not in START_CHOICES:
            raise ValueError(f"start must be one of {', '.join(START_CHOICES)}, got {self.start!r}")
        if self.battery_mah is not None and not (
            isinstance(self.battery_mah, int | float)
            and math.isfinite(self.battery_mah)
            and 1.0 <= self.battery_mah <= 1.0e6
        ):
            raise ValueError(f"battery_mah must be within 1..1e6 mAh, got {self.battery_mah!r}")
        if math.isnan(self.turn_radius) or abs(self.turn_radius) < 5.0:
            raise ValueError(
                f"turn_radius must be at least 5 m in magnitude (inf = straight), got {self.turn_radius!r}"
            )


@dataclass(frozen=True)
class Spread:
    """The drawn parameter spread: the plant's factors on initial airspeed, mass and inertia."""

    airspeed_factor: float = 1.0
    mass_factor: float = 1.0
    inertia_factor: float = 1.0


@dataclass(frozen=True)
class Truth:
    """Ground truth. SI, rad; NED relative to home; altitude up above home; u/v/w air-relative body."""

    time_s: float
    time_usec: int
    north_m: float
    east_m: float
    altitude_m: float
    velocity_ned_mps: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    p_radps: float
    q_radps: float
    r_radps: float
    airspeed_mps: float
    u_mps: float
    v_mps: float
    w_mps: float
    alpha_rad: float
    beta_rad: float
    course_rad: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    elevon_right_rad: float
    elevon_left_rad: float
    throttle: float
    specific_force_mps2: tuple[float, float, float]
    gust_body_mps: tuple[float, float, float]
    crashed: bool = False


@dataclass(frozen=True)
class Crash:
    """Where and how the aircraft came down: HIL time (s), position (deg, m north/east of home),
    airspeed, ground speed and descent rate (m/s, positive down) in the last good state before
    contact, and the cause (``ground contact`` or why the state could not be flown on)."""

    time_s: float
    lat_deg: float
    lon_deg: float
    north_m: float
    east_m: float
    airspeed_mps: float
    ground_speed_mps: float
    descent_mps: float
    cause: str

    def describe(self) -> str:
        """One line for a log: time, position, speeds."""
        return (
            f"CRASH at t={self.time_s:.2f} s: {self.cause} at {self.lat_deg:.6f}, {self.lon_deg:.6f} "
            f"({self.north_m:.1f} m N, {self.east_m:.1f} m E of home), airspeed {self.airspeed_mps:.1f} m/s, "
            f"ground speed {self.ground_speed_mps:.1f} m/s, descending {self.descent_mps:.1f} m/s"
        )


#: beyond this distance from home (m) a state counts as numerically broken (and cannot be put down)
_FAR_M = 1.0e6
#: a failed step from below this height (m) touched the ground (one 0.01 s step at 200 m/s descent)
_CONTACT_BAND_M = 2.0


@dataclass(frozen=True)
class Touchdown:
    """A landing's first contact: HIL time (s), sink rate and ground speed (m/s), pitch and roll (rad)
    in the last state before it, and where (m north, east of home)."""

    time_s: float
    sink_mps: float
    ground_speed_mps: float
    pitch_rad: float
    roll_rad: float
    north_m: float
    east_m: float

    def describe(self) -> str:
        return (
            f"touchdown at t={self.time_s:.2f} s, {self.north_m:.1f} m N, {self.east_m:.1f} m E of home: "
            f"sinking {self.sink_mps:.2f} m/s, {self.ground_speed_mps:.1f} m/s over the ground, "
            f"pitch {math.degrees(self.pitch_rad):.1f} deg, roll {math.degrees(self.roll_rad):.1f} deg"
        )


@dataclass
class _Stroke:
    """The launcher's stroke in progress: rail start (NED m), heading and held pitch (rad), the speed
    at the end (m/s), its length and the steps done (0.01 s each)."""

    start: tuple[float, float, float]
    heading_rad: float
    pitch_rad: float
    speed_mps: float
    steps: int
    done: int = 0


@dataclass
class _Streams:
    spread: np.random.Generator
    turbulence: np.random.Generator
    disturbance: np.random.Generator
    sensors: np.random.Generator


@dataclass
class Plant:
    """See the module docstring. ``airframe`` is the nominal aircraft; ``self.airframe`` after the spread
    is the one actually flown (``self.spread`` holds the factors)."""

    nominal: Airframe
    config: PlantConfig = field(default_factory=PlantConfig)

    def __post_init__(self) -> None:
        cfg = self.config
        cfg.validate()
        seqs = np.random.SeedSequence(cfg.seed).spawn(4)
        self._rng = _Streams(*(np.random.default_rng(s) for s in seqs))
        s = cfg.spread
        if s > 0:
            f_v, f_m, f_j = 1.0 + self._rng.spread.uniform(-s, s, 3)
        else:
            f_v = f_m = f_j = 1.0
        self.spread = Spread(float(f_v), float(f_m), float(f_j))
        self.airframe = self.nominal.scaled(mass=self.spread.mass_factor, inertia=self.spread.inertia_factor)
        self._prm = self.airframe.vector()
        home_lat, home_lon, home_alt = cfg.home
        self._frame = LocalFrame(home_lat, home_lon, home_alt)
        self._alt_ref = float(home_alt)
        self.trim = trim(
            self.nominal,
            airspeed=cfg.airspeed * self.spread.airspeed_factor,
            altitude=home_alt + cfg.altitude,
            turn_radius=cfg.turn_radius,
        )
        tr = self.trim
        x = tr.state.copy()
        dyn.euler_to_quat(tr.phi, tr.theta, cfg.heading_rad, x[6:10])
        x[2] = -cfg.altitude
        self._wind = np.array(cfg.wind_ned, dtype=float)
        # the trim is air-relative: add the steady wind, carried into body axes, to the inertial velocity
        x[3:6] += dyn.ned_to_body(x[6], x[7], x[8], x[9], *self._wind)
        self._x = x
        self._surf = np.array([tr.elevon_right, tr.elevon_left, tr.throttle])
        self._gnd = cfg.ground.vector(self.airframe)
        self._contact = np.zeros(N_CONTACT)
        self._resting = False
        self._stroke: _Stroke | None = None
        self._stall_mps: float | None = None
        #: launches fired so far
        self.launches = 0
        #: every landing's touchdown, in order
        self.touchdowns: list[Touchdown] = []
        if cfg.start == "ground":
            self._put_at_rest(cfg.heading_rad)
            self._surf[:] = 0.0
        self._cmd = self._surf.copy()
        spec = self.nominal.battery
        if spec is not None and cfg.battery_mah is not None:
            spec = spec.with_capacity(cfg.battery_mah)
        #: the pack (None: the airframe has no [battery] table)
        self.battery: Battery | None = Battery(spec) if spec is not None else None
        self._disk_area = self.nominal.disk_area_m2
        self._w20 = TURBULENCE_W20[cfg.turbulence]
        self._gust_state = np.zeros(dyn.N_GUST_STATE)
        self._gust = np.zeros(3)
        self._aux = np.zeros(dyn.N_AUX)
        self._no_noise = np.zeros((1, 3))
        self._steps = 0
        self._crashed = False
        self.crash: Crash | None = None
        self._obs = np.zeros(T_SIZE)
        self._sensor_model = SensorModel(self._rng.sensors)
        self._update_aux()
        self._truth = self._make_truth()
        self._sensors = self._sensor_model.sample(
            self._x, self._aux, self._truth, self._alt_amsl(), gps_due=True
        )

    # ---- public -------------------------------------------------------------------------------
    @property
    def truth(self) -> Truth:
        return self._truth

    @property
    def sensors(self) -> Sensors:
        return self._sensors

    @property
    def state(self) -> np.ndarray:
        """A copy of the 13-element physics state (see :mod:`sim.dynamics`)."""
        return self._x.copy()

    @property
    def on_ground(self) -> bool:
        """A belly point touches the ground (or the aircraft rests on it)."""
        return self._resting or self._contact[0] != 0.0

    @property
    def resting(self) -> bool:
        """At rest on the ground, the state held exactly."""
        return self._resting

    @property
    def launching(self) -> bool:
        """On the launcher's rail."""
        return self._stroke is not None

    @property
    def battery_reading(self) -> BatteryReading | None:
        """What a power module on the pack reads after the last step (None: no battery model)."""
        return self.battery.reading() if self.battery is not None else None

    @property
    def thrust_n(self) -> float:
        """Propeller thrust (N, body x) at the last forces evaluation; negative when windmilling."""
        return float(self._aux[6])

    @property
    def power_demand_w(self) -> float:
        """Electrical power (W) the pack delivers in the present state: the propeller's thrust at the
        airspeed and density of the last forces evaluation, plus the avionics; no thrust with the
        throttle closed or after a crash. 0 without a pack."""
        if self.battery is None:
            return 0.0
        aux = self._aux  # airspeed, ..., thrust, rho
        thrust = 0.0 if self._surf[2] <= 0.0 or self._crashed else float(aux[6])
        return self.battery.demand_w(thrust, float(aux[0]), float(aux[7]), self._disk_area)

    @property
    def steps(self) -> int:
        """Physics steps taken so far (time = steps x 0.01 s)."""
        return self._steps

    def step(
        self,
        elevon_right_rad: float,
        elevon_left_rad: float,
        throttle: float,
        duration: float = 0.05,
        armed: bool = False,
    ) -> Truth:
        """Hold these commands for ``duration`` seconds (a whole number of 0.01 s steps) and advance.

        Commands are clipped (each surface to +-limit, throttle 0..1) and the surfaces slew at the rate
        limit. ``armed``: the autopilot says it is armed; resting on the ground, armed, with throttle at
        or above the launcher's ``arm_throttle``, the launcher fires (sim/ground.py). Raises ValueError
        on a non-finite command or a duration that is not k x 0.01 s, k >= 1.
        """
        cmd = (float(elevon_right_rad), float(elevon_left_rad), float(throttle))
        if not all(math.isfinite(c) for c in cmd):
            raise ValueError(f"commands must be finite, got {cmd!r}")
        n = round(duration / DT)
        if n < 1 or abs(n * DT - duration) > 1e-9:
            raise ValueError(f"duration must be a positive multiple of {DT} s, got {duration!r}")
        self._cmd[:] = cmd
        if self.battery is not None and self.battery.flat:
            self._cmd[2] = 0.0  # the speed controller's cutoff latched: no power to the motor
        if self._resting and armed and not self._crashed and cmd[2] >= self.config.launcher.arm_throttle:
            self._fire_launcher()
        gps_before = self._steps // 10
        if self.config.disturbance == "paper":
            remaining = n
            while remaining > 0:  # the disturbance lands on the 0.1 s grid, between integration chunks
                if self._steps % DISTURBANCE_PERIOD_STEPS == 0:
                    self._apply_disturbance()
                chunk = min(remaining, DISTURBANCE_PERIOD_STEPS - self._steps % DISTURBANCE_PERIOD_STEPS)
                self._integrate(chunk)
                self._discharge(chunk)
                remaining -= chunk
        else:
            self._integrate(n)
            self._discharge(n)
        self._truth = self._make_truth()
        self._sensors = self._sensor_model.sample(
            self._x, self._aux, self._truth, self._alt_amsl(), gps_due=self._steps // 10 != gps_before
        )
        return self._truth

    def declare_crash(self, cause: str) -> None:
        """End the flight here (the state cannot be carried on, say it does not fit a HIL message):
        record it as a crash at the current time and put the aircraft down at rest. Idempotent."""
        if self._crashed:
            return
        self._record_crash(self._truth, cause)
        self._ground()
        self._truth = self._make_truth()
        self._sensors = self._sensor_model.sample(
            self._x, self._aux, self._truth, self._alt_amsl(), gps_due=True
        )

    # ---- internals ----------------------------------------------------------------------------
    def _discharge(self, n: int) -> None:
        """The pack delivers ``n`` steps of the power the state now asks for."""
        if self.battery is None:
            return
        self.battery.step(self.power_demand_w, n * DT)
        if self.battery.flat:
            self._cmd[2] = 0.0

    def _record_crash(self, t: Truth, cause: str) -> None:
        vn, ve, vd = t.velocity_ned_mps
        self.crash = Crash(
            t.time_s, t.lat_deg, t.lon_deg, t.north_m, t.east_m, t.airspeed_mps, math.hypot(vn, ve), vd, cause
        )
        self._crashed = True

    def _ground(self) -> None:
        """Put the aircraft on the ground at rest where it came down (home if that is no place)."""
        x = self._x
        if not all(math.isfinite(v) and abs(v) < _FAR_M for v in x[0:2]):
            x[0:2] = 0.0
        if not all(math.isfinite(v) for v in x[6:10]) or abs(float(np.dot(x[6:10], x[6:10])) - 1.0) > 0.1:
            x[6:10] = (1.0, 0.0, 0.0, 0.0)
        x[2] = 0.0
        x[3:6] = 0.0
        x[10:13] = 0.0
        self._gust[:] = 0.0
        self._stroke = None
        self._update_aux()

    def _alt_amsl(self) -> float:
        return self._alt_ref - self._x[2]

    def _integrate(self, n: int) -> None:
        if self._crashed:
            self._steps += n
            return
        while self._stroke is not None and n > 0:
            self._stroke_step()
            n -= 1
        if n == 0:
            return
        if self._resting:
            if not self._rest_broken():
                self._slew_surfaces(n)
                self._steps += n
                return
            self._resting = False
        noise = self._rng.turbulence.standard_normal((n, 3)) if self._w20 > 0 else self._no_noise
        done = dyn.integrate_ground(
            self._x,
            self._surf,
            self._cmd,
            self._prm,
            self._alt_ref,
            self._wind,
            self._w20,
            self._gust_state,
            self._gust,
            noise,
            n,
            DT,
            self._aux,
            self._gnd,
            self._contact,
        )
        if done < n:
            # ground contact (or a numerically broken state) in step done + 1: record the last good
            # state at that time, then the aircraft stays where it came down
            self._steps += done + 1
            self._update_aux()
            contact = self._make_truth()
            # the last good state is within one step of where the next one failed: near the ground
            # it was contact, higher up the state stopped being finite
            near_ground = -self._x[2] < _CONTACT_BAND_M
            cause = CAUSES.get(int(self._contact[1]), "ground contact")
            self._record_crash(contact, cause if near_ground else "state no longer finite")
            self._ground()
            self._steps += n - done - 1
        else:
            self._steps += n
            self._settle()
        if self._contact[2]:
            c, x = self._contact, self._x
            self.touchdowns.append(
                Touchdown(self._steps / 100.0, c[3], c[4], c[5], c[6], float(x[0]), float(x[1]))
            )
            c[2] = 0.0

    # ---- the ground and the launcher ----------------------------------------------------------
    def _put_at_rest(self, heading_rad: float) -> None:
        """Rest level on the belly at home, on ``heading_rad``."""
        x = self._x
        psi = heading_rad
        x[0], x[1] = 0.0, 0.0
        x[2] = -self.config.ground.rest_height_m(self.airframe)
        x[3:6] = 0.0
        x[10:13] = 0.0
        dyn.euler_to_quat(0.0, 0.0, psi, x[6:10])
        self._contact[0] = 1.0
        self._resting = True

    def _settle(self) -> None:
        """Touching the ground and (nearly) still: come to rest, the state held from now on."""
        x = self._x
        if self._contact[0] == 0.0:
            return
        speed = math.sqrt(float(np.dot(x[3:6], x[3:6])))
        rate = math.sqrt(float(np.dot(x[10:13], x[10:13])))
        if speed < REST_SPEED_MPS and rate < REST_RATE_RADPS:
            x[3:6] = 0.0
            x[10:13] = 0.0
            self._resting = True
            self._update_aux()

    def _rest_broken(self) -> bool:
        """The forces on the resting aircraft (air, thrust, weight) lift it or overcome static friction."""
        x, fm = self._x, np.empty(6)
        aux = np.empty(dyn.N_AUX)
        de = 0.5 * (self._cmd[0] + self._cmd[1])
        da = 0.5 * (self._cmd[0] - self._cmd[1])
        w = self._wind
        thr = min(max(self._cmd[2], 0.0), 1.0)
        dyn.forces(x, de, da, thr, self._prm, self._alt_ref, w[0], w[1], w[2], 0.0, 0.0, 0.0, fm, aux)
        fn, fe, fd = dyn.body_to_ned(x[6], x[7], x[8], x[9], fm[0], fm[1], fm[2])
        return fd <= 0.0 or math.hypot(fn, fe) > self.config.ground.friction * fd

    def _slew_surfaces(self, n: int) -> None:
        lim = self.airframe.surface_limit_rad
        slew = self.airframe.surface_rate_radps * DT * n
        for i in (0, 1):
            want = min(max(self._cmd[i], -lim), lim)
            self._surf[i] += min(max(want - self._surf[i], -slew), slew)
        self._surf[2] = min(max(self._cmd[2], 0.0), 1.0)

    def _fire_launcher(self) -> None:
        """Start the catapult's stroke from where the aircraft rests, on its heading."""
        cfg, x = self.config, self._x
        if self._stall_mps is None:
            self._stall_mps = stall_speed(self.nominal, self._alt_amsl())
        speed = cfg.launcher.speed_factor * self._stall_mps
        incidence = trim(self.nominal, airspeed=speed, altitude=self._alt_amsl()).alpha
        _, _, psi = dyn.quat_to_euler(x[6], x[7], x[8], x[9])
        self._resting = False
        self._contact[0] = 0.0
        self._stroke = _Stroke(
            start=(float(x[0]), float(x[1]), float(x[2])),
            heading_rad=psi,
            pitch_rad=cfg.launcher.rail_rad + incidence,
            speed_mps=speed,
            steps=max(1, round(cfg.launcher.stroke_s / DT)),
        )
        self.launches += 1

    def _stroke_step(self) -> None:
        """One 0.01 s step on the rail: uniform acceleration along it, the attitude held."""
        st, x = self._stroke, self._x
        rail = self.config.launcher.rail_rad
        st.done += 1
        t = st.done * DT
        accel = st.speed_mps / (st.steps * DT)
        along, speed = 0.5 * accel * t * t, accel * t
        dn, de, dd = (
            math.cos(rail) * math.cos(st.heading_rad),
            math.cos(rail) * math.sin(st.heading_rad),
            -math.sin(rail),
        )
        x[0], x[1], x[2] = st.start[0] + along * dn, st.start[1] + along * de, st.start[2] + along * dd
        dyn.euler_to_quat(0.0, st.pitch_rad, st.heading_rad, x[6:10])
        x[3:6] = dyn.ned_to_body(x[6], x[7], x[8], x[9], speed * dn, speed * de, speed * dd)
        x[10:13] = 0.0
        self._slew_surfaces(1)
        self._steps += 1
        if st.done >= st.steps:
            self._stroke = None  # let go: free flight from here
        self._update_aux()

    def _update_aux(self) -> None:
        fm = np.empty(6)
        de = 0.5 * (self._surf[0] + self._surf[1])
        da = 0.5 * (self._surf[0] - self._surf[1])
        w, g = self._wind, self._gust
        dyn.forces(
            self._x,
            de,
            da,
            self._surf[2],
            self._prm,
            self._alt_ref,
            w[0],
            w[1],
            w[2],
            g[0],
            g[1],
            g[2],
            fm,
            self._aux,
        )
        dyn.contact_forces(self._x, self._gnd, self._prm[P_MASS], fm, self._aux)

    def _apply_disturbance(self) -> None:
        x = self._x
        wb = np.array(dyn.ned_to_body(x[6], x[7], x[8], x[9], *self._wind)) + self._gust
        paper_disturbance(x, self._rng.disturbance, wb)

    def _make_truth(self) -> Truth:
        x, aux = self._x, self._aux
        truth_values(x, aux, self._frame.vector, self._obs)
        o = self._obs.tolist()
        xs = x.tolist()
        return Truth(
            time_s=self._steps / 100.0,
            time_usec=self._steps * STEP_USEC,
            north_m=xs[0],
            east_m=xs[1],
            altitude_m=-xs[2],
            velocity_ned_mps=(o[T_VN], o[T_VE], o[T_VD]),
            quaternion=(xs[6], xs[7], xs[8], xs[9]),
            roll_rad=o[T_PHI],
            pitch_rad=o[T_THETA],
            yaw_rad=o[T_PSI],
            p_radps=xs[10],
            q_radps=xs[11],
            r_radps=xs[12],
            airspeed_mps=float(aux[0]),
            u_mps=o[T_UR],
            v_mps=o[T_VR],
            w_mps=o[T_WR],
            alpha_rad=float(aux[1]),
            beta_rad=float(aux[2]),
            course_rad=o[T_COURSE],
            lat_deg=o[T_LAT],
            lon_deg=o[T_LON],
            alt_amsl_m=o[T_ALT],
            elevon_right_rad=float(self._surf[0]),
            elevon_left_rad=float(self._surf[1]),
            throttle=float(self._surf[2]),
            specific_force_mps2=(float(aux[3]), float(aux[4]), float(aux[5])),
            gust_body_mps=(float(self._gust[0]), float(self._gust[1]), float(self._gust[2])),
            crashed=self._crashed,
        )
