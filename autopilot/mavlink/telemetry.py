"""Telemetry: which messages each link streams and how often, and how each is built.

Streams are scheduled on HIL time (so a tlog of a fast run is as dense as a real-time one) and,
when the plant clock does not move (before it connects, or while it is held), on the wall clock; a
per-stream cap on the wall-clock rate keeps a 100x run from flooding clients. Pure: the caller
passes both clocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.battery import BatteryFigures, Level
from autopilot.control.api import ActuatorCommand
from autopilot.estimator import Estimate
from autopilot.modes import AUTOPILOT_ID, Identity, Mode, custom_mode
from mavwire.dialect import mav
from mavwire.hil import SURFACE_FULL_SCALE_RAD

HEARTBEAT = mav.MAVLINK_MSG_ID_HEARTBEAT
SYS_STATUS = mav.MAVLINK_MSG_ID_SYS_STATUS
SYSTEM_TIME = mav.MAVLINK_MSG_ID_SYSTEM_TIME
GPS_RAW_INT = mav.MAVLINK_MSG_ID_GPS_RAW_INT
ATTITUDE = mav.MAVLINK_MSG_ID_ATTITUDE
LOCAL_POSITION_NED = mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED
GLOBAL_POSITION_INT = mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
MISSION_CURRENT = mav.MAVLINK_MSG_ID_MISSION_CURRENT
SERVO_OUTPUT_RAW = mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW
NAV_CONTROLLER_OUTPUT = mav.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT
VFR_HUD = mav.MAVLINK_MSG_ID_VFR_HUD
BATTERY_STATUS = mav.MAVLINK_MSG_ID_BATTERY_STATUS
AUTOPILOT_VERSION = mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION
HOME_POSITION = mav.MAVLINK_MSG_ID_HOME_POSITION
EXTENDED_SYS_STATE = mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
WIND = mav.MAVLINK_MSG_ID_WIND  # ArduPilot's; MAVSDK telemetry.wind reads WIND_COV
WIND_COV = mav.MAVLINK_MSG_ID_WIND_COV
FLIGHT_INFORMATION = mav.MAVLINK_MSG_ID_FLIGHT_INFORMATION
FENCE_STATUS = mav.MAVLINK_MSG_ID_FENCE_STATUS  # built only while a fence is enabled

#: default stream intervals (s)
DEFAULT_INTERVALS = {
    HEARTBEAT: 1.0,
    SYS_STATUS: 1.0,
    SYSTEM_TIME: 1.0,
    GPS_RAW_INT: 0.2,
    GLOBAL_POSITION_INT: 0.1,
    ATTITUDE: 0.1,
    VFR_HUD: 0.2,
    NAV_CONTROLLER_OUTPUT: 0.1,
    SERVO_OUTPUT_RAW: 0.1,
    MISSION_CURRENT: 1.0,
    HOME_POSITION: 5.0,
    EXTENDED_SYS_STATE: 1.0,
    BATTERY_STATUS: 1.0,
    LOCAL_POSITION_NED: 0.2,
    WIND: 1.0,
    WIND_COV: 1.0,
    FLIGHT_INFORMATION: 1.0,
    FENCE_STATUS: 1.0,
}
#: messages that may be streamed or requested
BUILDABLE = frozenset(DEFAULT_INTERVALS) | {AUTOPILOT_VERSION}
#: REQUEST_DATA_STREAM stream id -> messages (MAV_DATA_STREAM, as ArduPilot groups them)
DATA_STREAMS = {
    mav.MAV_DATA_STREAM_RAW_SENSORS: (SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT),
    mav.MAV_DATA_STREAM_EXTENDED_STATUS: (
        SYS_STATUS,
        GPS_RAW_INT,
        NAV_CONTROLLER_OUTPUT,
        MISSION_CURRENT,
        FENCE_STATUS,
    ),
    mav.MAV_DATA_STREAM_RC_CHANNELS: (SERVO_OUTPUT_RAW,),
    mav.MAV_DATA_STREAM_POSITION: (GLOBAL_POSITION_INT, LOCAL_POSITION_NED),
    mav.MAV_DATA_STREAM_EXTRA1: (ATTITUDE,),
    mav.MAV_DATA_STREAM_EXTRA2: (VFR_HUD,),
    mav.MAV_DATA_STREAM_EXTRA3: (BATTERY_STATUS, EXTENDED_SYS_STATE, WIND, WIND_COV, FLIGHT_INFORMATION),
}

_GYRO = mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
_ACCEL = mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
_MAG = mav.MAV_SYS_STATUS_SENSOR_3D_MAG
_BARO = mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
_DIFF = mav.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
_GPS = mav.MAV_SYS_STATUS_SENSOR_GPS
_MOTORS = mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
_AHRS = mav.MAV_SYS_STATUS_AHRS
_BATTERY = mav.MAV_SYS_STATUS_SENSOR_BATTERY
_PREARM = mav.MAV_SYS_STATUS_PREARM_CHECK
_GEOFENCE = mav.MAV_SYS_STATUS_GEOFENCE
_SENSORS = _GYRO | _ACCEL | _MAG | _BARO | _DIFF | _GPS | _AHRS
#: the geofence bit is present only when there is a fence (:class:`FenceReport`), enabled when
#: FENCE_ENABLE is set; its health bit is set as ArduPilot sets it (healthy = not breached), also
#: without a fence, since MAVProxy announces "fence breach" for a cleared one
SENSORS_PRESENT = _SENSORS | _MOTORS | _BATTERY | _PREARM

#: flight_sw_version 0.1.0, type official (255)
FLIGHT_SW_VERSION = (0 << 24) | (1 << 16) | (0 << 8) | 255
_CAPS = (
    mav.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mav.MAV_PROTOCOL_CAPABILITY_FTP  # read-only (autopilot/mavlink/ftp.py)
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)
CAPABILITIES = {
    Identity.ARDUPILOT: _CAPS | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
    Identity.PX4: _CAPS | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
}


class StreamSet:
    """One link's stream intervals (s; 0 = off) and send times on both clocks."""

    def __init__(self) -> None:
        self.intervals = dict(DEFAULT_INTERVALS)
        self._last: dict[int, tuple[float, float]] = {}

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics: 0 default, -1 off, else microseconds. False if unknown."""
        if msg_id not in BUILDABLE or msg_id == AUTOPILOT_VERSION:
            return False
        if interval_us == 0:
            self.intervals[msg_id] = DEFAULT_INTERVALS.get(msg_id, 0.0)
        elif interval_us < 0:
            self.intervals[msg_id] = 0.0
        else:
            self.intervals[msg_id] = interval_us * 1e-6
        return True

    def set_data_stream(self, stream_id: int, rate_hz: float, start: bool) -> None:
        ids = (
            sorted({m for group in DATA_STREAMS.values() for m in group})
            if stream_id == 0
            else DATA_STREAMS.get(stream_id, ())
        )
        for msg_id in ids:
            self.intervals[msg_id] = (
                (1.0 / rate_hz if rate_hz > 0 else DEFAULT_INTERVALS[msg_id]) if start else 0.0
            )

    def due(self, sim_s: float, wall_s: float, wall_cap_hz: float) -> list[int]:
        """Messages due now; marks them sent."""
        min_wall = 1.0 / wall_cap_hz if wall_cap_hz > 0 else 0.0
        out = []
        for msg_id, interval in self.intervals.items():
            if interval <= 0.0:
                continue
            last = self._last.get(msg_id)
            if last is not None:
                sim_gap, wall_gap = sim_s - last[0], wall_s - last[1]
                # the tolerance keeps a 0.1 s stream from slipping to 0.15 s on 0.05 s ticks
                if wall_gap < min_wall or (sim_gap < interval - 1e-6 and wall_gap < interval):
                    continue
            self._last[msg_id] = (sim_s, wall_s)
            out.append(msg_id)
        return out


@dataclass
class NavStatus:
    """What guidance is doing, for NAV_CONTROLLER_OUTPUT (rad, m, m/s)."""

    nav_roll_rad: float = 0.0
    nav_pitch_rad: float = 0.0
    nav_bearing_rad: float = 0.0
    target_bearing_rad: float = 0.0
    wp_dist_m: float = 0.0
    alt_error_m: float = 0.0
    aspd_error_mps: float = 0.0
    xtrack_m: float = 0.0


@dataclass(frozen=True, slots=True)
class FenceReport:
    """The geofence as SYS_STATUS and FENCE_STATUS report it (there is one: some check runs).
    ``breach_type`` is a FENCE_BREACH value, ``breach_time_ms`` the boot time of the last breach."""

    enabled: bool
    breached: bool
    breach_count: int
    breach_type: int
    breach_time_ms: int


@dataclass
class Snapshot:
    """Everything a telemetry message reports, gathered by the vehicle each time it sends."""

    time_s: float
    identity: Identity
    mode: Mode
    armed: bool
    estimate: Estimate | None
    home: tuple[float, float, float] | None  # lat deg, lon deg, alt m AMSL
    gps: tuple[int, int, int, int] = (0, 9999, 9999, 0)  # fix_type, eph, epv, satellites
    plant_ok: bool = False
    prearm_ok: bool = False
    actuators: ActuatorCommand | None = None
    servo_pwm: dict[int, int] = field(default_factory=dict)  # DO_SET_SERVO's auxiliary outputs (us)
    nav: NavStatus = field(default_factory=NavStatus)
    mission_seq: int = 0
    mission_total: int = 0
    mission_state: int = 1
    mission_mode: int = 0
    battery: BatteryFigures | None = None  # the power module's figures (None: no reading yet)
    wall_unix_s: float = 0.0
    hil: bool = True
    crashed: bool = False  # down on the ground after a crash (landed state ON_GROUND)
    landed_state: int | None = None  # MAV_LANDED_STATE the vehicle works out (None: from ``crashed``)
    armed_unix_s: float | None = None  # when it armed (Unix s on the autopilot's HIL clock), None disarmed
    fence: FenceReport | None = None  # None: no fence (SYS_STATUS claims none)


#: battery failsafe level -> MAV_BATTERY_CHARGE_STATE
CHARGE_STATES = {
    Level.NONE: mav.MAV_BATTERY_CHARGE_STATE_OK,
    Level.LOW: mav.MAV_BATTERY_CHARGE_STATE_LOW,
    Level.CRITICAL: mav.MAV_BATTERY_CHARGE_STATE_CRITICAL,
}


def battery_figures(battery: BatteryFigures | None) -> tuple[int, int, int]:
    """(voltage mV, current cA, remaining %) as SYS_STATUS and BATTERY_STATUS carry them; unknown:
    UINT16_MAX, -1, -1."""
    if battery is None:
        return 0xFFFF, -1, -1
    r = battery.reading
    volts_mv = min(max(round(r.voltage_v * 1000), 0), 0xFFFE)
    current_ca = -1 if r.current_a is None else min(max(round(r.current_a * 100), -1), 0x7FFF)
    remaining_pct = -1 if battery.remaining is None else min(max(round(battery.remaining * 100), 0), 100)
    return volts_mv, current_ca, remaining_pct


def landed_state(snap: Snapshot) -> int:
    """MAV_LANDED_STATE: the vehicle's (autopilot.commander.Commander.landed_state: take-off, landing,
    on the ground, in the air); without one, on the ground after a crash, in the air once there is an
    estimate, undefined before."""
    if snap.landed_state is not None:
        return snap.landed_state
    if snap.crashed:
        return mav.MAV_LANDED_STATE_ON_GROUND
    return mav.MAV_LANDED_STATE_IN_AIR if snap.estimate is not None else mav.MAV_LANDED_STATE_UNDEFINED


def base_mode(snap: Snapshot) -> int:
    return mode_flags(snap.mode, snap.armed, snap.hil)


def mode_flags(mode: Mode, armed: bool, hil: bool) -> int:
    """MAV_MODE_FLAG bits for ``mode``: custom mode enabled always, HIL while simulating."""
    bits = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if hil:
        bits |= mav.MAV_MODE_FLAG_HIL_ENABLED
    auto, guided, stabilize = (
        mav.MAV_MODE_FLAG_AUTO_ENABLED,
        mav.MAV_MODE_FLAG_GUIDED_ENABLED,
        mav.MAV_MODE_FLAG_STABILIZE_ENABLED,
    )
    if mode in (Mode.AUTO, Mode.RTL, Mode.LOITER, Mode.TAKEOFF):
        bits |= auto | guided | stabilize
    elif mode == Mode.GUIDED:
        bits |= guided | stabilize
    elif mode == Mode.FBWA:
        bits |= stabilize
    else:
        bits |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if armed:
        bits |= mav.MAV_MODE_FLAG_SAFETY_ARMED
    return bits


def build(msg_id: int, snap: Snapshot):
    """The message ``msg_id`` for ``snap``, or None when there is nothing to report yet."""
    boot_ms = int(snap.time_s * 1000) & 0xFFFFFFFF
    est = snap.estimate
    if msg_id == HEARTBEAT:
        return mav.MAVLink_heartbeat_message(
            mav.MAV_TYPE_FIXED_WING,
            AUTOPILOT_ID[snap.identity],
            base_mode(snap),
            custom_mode(snap.mode, snap.identity),
            mav.MAV_STATE_ACTIVE if snap.armed else mav.MAV_STATE_STANDBY,
            3,
        )
    if msg_id == SYS_STATUS:
        health = (_SENSORS | _AHRS | _MOTORS) if snap.plant_ok and est is not None else 0
        battery = snap.battery
        # as ArduPilot: the battery is unhealthy once a failsafe level is reached
        healthy_battery = battery is None or battery.level == Level.NONE
        health |= (_BATTERY if healthy_battery else 0) | (_PREARM if snap.prearm_ok else 0)
        fence = snap.fence
        health |= 0 if fence is not None and fence.enabled and fence.breached else _GEOFENCE
        present = SENSORS_PRESENT | (_GEOFENCE if fence is not None else 0)
        enabled = SENSORS_PRESENT | (_GEOFENCE if fence is not None and fence.enabled else 0)
        volts_mv, current_ca, remaining_pct = battery_figures(battery)
        return mav.MAVLink_sys_status_message(
            present,
            enabled,
            health,
            200,
            volts_mv,
            current_ca,
            remaining_pct,
            0,
            0,
            0,
            0,
            0,
            0,
        )
    if msg_id == SYSTEM_TIME:
        return mav.MAVLink_system_time_message(int(snap.wall_unix_s * 1e6), boot_ms)
    if msg_id == AUTOPILOT_VERSION:
        return mav.MAVLink_autopilot_version_message(
            CAPABILITIES[snap.identity], FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 1
        )
    if msg_id == HOME_POSITION:
        if snap.home is None:
            return None
        lat, lon, alt = snap.home
        return mav.MAVLink_home_position_message(
            int(round(lat * 1e7)),
            int(round(lon * 1e7)),
            int(round(alt * 1000)),
            0.0,
            0.0,
            0.0,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            int(snap.time_s * 1e6),
        )
    if msg_id == EXTENDED_SYS_STATE:
        return mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED, landed_state(snap))
    if msg_id == MISSION_CURRENT:
        total = snap.mission_total if snap.mission_total > 0 else 0xFFFF
        return mav.MAVLink_mission_current_message(
            snap.mission_seq, total, snap.mission_state, snap.mission_mode
        )
    if msg_id == FENCE_STATUS:
        fence = snap.fence
        if fence is None or not fence.enabled:
            return None
        return mav.MAVLink_fence_status_message(
            int(fence.breached),
            fence.breach_count & 0xFFFF,
            fence.breach_type,
            fence.breach_time_ms & 0xFFFFFFFF,
            mav.FENCE_MITIGATE_NONE,
        )
    if msg_id == FLIGHT_INFORMATION:
        # this SITL is airborne when it arms, so the take-off time is the arming time
        armed_us = int(snap.armed_unix_s * 1e6) if snap.armed_unix_s is not None else 0
        return mav.MAVLink_flight_information_message(boot_ms, armed_us, armed_us, armed_us, 0)
    if msg_id == BATTERY_STATUS:
        battery = snap.battery
        if battery is None:
            return None
        volts_mv, current_ca, remaining_pct = battery_figures(battery)
        r = battery.reading
        energy_hj = -1 if r.consumed_wh is None else min(round(r.consumed_wh * 36.0), 2**31 - 1)
        return mav.MAVLink_battery_status_message(
            0,
            mav.MAV_BATTERY_FUNCTION_ALL,
            mav.MAV_BATTERY_TYPE_LIPO,
            0x7FFF,  # temperature unknown
            [volts_mv] + [0xFFFF] * 9,  # the whole pack in cell 0: cells not measured
            current_ca,
            min(round(r.consumed_mah), 2**31 - 1),
            energy_hj,
            remaining_pct,
            0,
            CHARGE_STATES[battery.level],
        )
    if est is None:
        return None
    s = est.state
    vn, ve, vd = s.velocity_ned_mps
    hdg_cdeg = int(round(math.degrees(s.yaw_rad) * 100)) % 36000
    home_alt = snap.home[2] if snap.home else 0.0
    if msg_id == GPS_RAW_INT:
        fix, eph, epv, sats = snap.gps
        cog = int(round(math.degrees(s.course_rad) * 100)) % 36000
        return mav.MAVLink_gps_raw_int_message(
            int(s.time_s * 1e6),
            fix,
            int(round(est.lat_deg * 1e7)),
            int(round(est.lon_deg * 1e7)),
            int(round(est.alt_amsl_m * 1000)),
            eph,
            epv,
            int(round(math.hypot(vn, ve) * 100)),
            cog,
            sats,
        )
    if msg_id == GLOBAL_POSITION_INT:
        return mav.MAVLink_global_position_int_message(
            boot_ms,
            int(round(est.lat_deg * 1e7)),
            int(round(est.lon_deg * 1e7)),
            int(round(est.alt_amsl_m * 1000)),
            int(round((est.alt_amsl_m - home_alt) * 1000)),
            int(round(vn * 100)),
            int(round(ve * 100)),
            int(round(vd * 100)),
            hdg_cdeg,
        )
    if msg_id == WIND:
        wn, we, wd = est.wind_ned
        # direction the wind comes from, degrees clockwise from north (ArduPilot's convention)
        from_deg = math.degrees(math.atan2(-we, -wn)) % 360.0
        return mav.MAVLink_wind_message(from_deg, math.hypot(wn, we), wd)  # speed_z down +, as ArduPilot
    if msg_id == WIND_COV:
        wn, we, wd = est.wind_ned
        nan = float("nan")  # the estimator keeps no variance: unknown, as the message allows
        return mav.MAVLink_wind_cov_message(
            int(s.time_s * 1e6), wn, we, wd, nan, nan, est.alt_amsl_m, nan, nan
        )
    if msg_id == LOCAL_POSITION_NED:
        return mav.MAVLink_local_position_ned_message(boot_ms, s.north_m, s.east_m, -s.altitude_m, vn, ve, vd)
    if msg_id == ATTITUDE:
        return mav.MAVLink_attitude_message(
            boot_ms, s.roll_rad, s.pitch_rad, s.yaw_rad, s.p_radps, s.q_radps, s.r_radps
        )
    if msg_id == VFR_HUD:
        throttle = int(round(100 * snap.actuators.throttle)) if snap.actuators else 0
        return mav.MAVLink_vfr_hud_message(
            s.airspeed_mps, math.hypot(vn, ve), hdg_cdeg // 100, throttle, est.alt_amsl_m, -vd
        )
    if msg_id == NAV_CONTROLLER_OUTPUT:
        n = snap.nav
        return mav.MAVLink_nav_controller_output_message(
            math.degrees(n.nav_roll_rad),
            math.degrees(n.nav_pitch_rad),
            int(round(math.degrees(n.nav_bearing_rad))),
            int(round(math.degrees(n.target_bearing_rad))),
            min(int(n.wp_dist_m), 65535),
            n.alt_error_m,
            n.aspd_error_mps,
            n.xtrack_m,
        )
    if msg_id == SERVO_OUTPUT_RAW:
        a = snap.actuators or ActuatorCommand(0.0, 0.0, 0.0)
        aux = snap.servo_pwm  # servos 3 and 5..16 (autopilot/outputs.py); 3 rests at 1500
        return mav.MAVLink_servo_output_raw_message(
            int(s.time_s * 1e6) & 0xFFFFFFFF,
            0,
            surface_pwm(a.elevon_right_rad),
            surface_pwm(a.elevon_left_rad),
            aux.get(3, 1500),
            int(round(1000 + 1000 * a.throttle)),
            *(aux.get(n, 0) for n in range(5, 17)),
        )
    return None


def surface_pwm(angle_rad: float) -> int:
    """Surface angle as a servo PWM: 1500 us neutral, +-500 us at +-25 deg (trailing edge down +)."""
    return int(round(1500 + 500 * angle_rad / SURFACE_FULL_SCALE_RAD))


# -- requests telemetry answers (routed by autopilot/requests.py) ------------------------------
# Each takes the vehicle (autopilot.requests.RequestContext), the link id and the typed request
# (autopilot/mavlink/requests.py) and returns the MAV_RESULT.


def message_interval(vehicle, link: int, r) -> int:
    """SET_MESSAGE_INTERVAL on the link it came from."""
    streams = vehicle.streams.get(link)
    if streams is None:
        return mav.MAV_RESULT_DENIED
    return (
        mav.MAV_RESULT_ACCEPTED
        if streams.set_interval(r.msg_id, r.interval_us)
        else mav.MAV_RESULT_UNSUPPORTED
    )


def request_message(vehicle, link: int, r) -> int:
    """REQUEST_MESSAGE (and the older commands that name one message): the message goes to the
    sender after the ack."""
    if r.msg_id not in BUILDABLE:
        return mav.MAV_RESULT_UNSUPPORTED
    if r.msg_id == HOME_POSITION and vehicle.frame is None:
        return mav.MAV_RESULT_TEMPORARILY_REJECTED
    built = build(r.msg_id, vehicle.snapshot())
    if built is not None:
        vehicle.after_ack(built)
    return mav.MAV_RESULT_ACCEPTED
