"""Commander: flight mode, arming with pre-arm checks, and every failsafe (GCS loss, plant silence).

Pure: the vehicle reports what it knows (plant link events, position, home, GCS heartbeats, all
with their wall-clock time) and asks for transitions; the commander answers with results and
reasons. The failsafe timers run on the wall clock because the GCS's heartbeats and the plant's
silence do (at 100x lockstep a 5 s timeout on HIL time would fire between two 1 Hz heartbeats).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from autopilot.modes import Mode
from autopilot.navigator.phases import LANDING, TAKING_OFF, Phase
from mavwire.dialect import mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED
TEMPORARILY_REJECTED = mav.MAV_RESULT_TEMPORARILY_REJECTED
DENIED = mav.MAV_RESULT_DENIED
FAILED = mav.MAV_RESULT_FAILED
UNSUPPORTED = mav.MAV_RESULT_UNSUPPORTED

#: FS_GCS_ACTION -> the mode the GCS-loss failsafe switches to (0: none)
GCS_LOSS_ACTIONS = {1: Mode.RTL, 2: Mode.LOITER}


#: a fixed wing flies far faster than this (m/s): slower, near the ground, it is down
REST_SPEED_MPS = 1.0
#: above this height over home (m) the aircraft is airborne (launched, or flying since the start)
AIRBORNE_M = 1.0
#: a speed lost within one board tick this large (m/s; 10 g at 0.05 s) is an impact, not a landing
IMPACT_DROP_MPS = 5.0


@dataclass(frozen=True, slots=True)
class Health:
    plant_ok: bool
    position_ok: bool
    home_ok: bool
    estimate_ok: bool = True  # the estimate is finite everywhere
    mission_ok: bool = True  # outside AUTO always; in AUTO, there is a mission to fly


def prearm_failures(health: Health) -> list[str]:
    """Reasons arming is refused, each naming the failed check (empty when it may arm)."""
    out = []
    if not health.plant_ok:
        out.append("plant link not connected")
    if not health.position_ok:
        out.append("no position estimate")
    elif not health.estimate_ok:
        out.append("estimator not valid")
    if not health.home_ok:
        out.append("home not set")
    if not health.mission_ok:
        out.append("AUTO with no mission")
    return out


class PlantVerdict(enum.Enum):
    """What the plant-silence failsafe decides: the link is lost (hold), or what answers on the
    connection is no plant at all (close it and connect again later)."""

    LOST = "lost"
    NOT_A_PLANT = "not a plant"


class Commander:
    """Mode and arming state plus the failsafe timers."""

    def __init__(self, initial_mode: Mode = Mode.MANUAL) -> None:
        self.mode = initial_mode
        self.armed = False
        #: the aircraft hit the ground (see :meth:`check_crash`); it stays down, disarmed
        self.crashed = False
        #: in the air (or sliding after a touchdown) rather than at rest on the ground; None before
        #: the first estimate (see :meth:`track_ground`)
        self.airborne: bool | None = None
        self._last_speed_mps: float | None = None
        #: the plant counts as up on its first tick, not on a connect
        self.plant_ok = False
        self._gcs_last_s: float | None = None
        self._gcs_failsafe = False
        self._plant_connected_at = 0.0
        self._plant_last_rx_s = 0.0
        self._plant_ticks = 0
        self._plant_ticks_at_connect = 0

    def arm(self, health: Health, force: bool) -> tuple[int, str]:
        if self.armed:
            return ACCEPTED, ""
        failures = prearm_failures(health) + (["crashed, on the ground"] if self.crashed else [])
        if failures and not force:
            return DENIED, "PreArm: " + ", ".join(failures)
        self.armed = True
        return ACCEPTED, "armed"

    def disarm(self, flying: bool = False, force: bool = False) -> tuple[int, str]:
        """Disarm; while ``flying`` only when forced (ArduPlane's rule: the force magic 21196)."""
        if not self.armed:
            return ACCEPTED, ""
        if flying and not force:
            return FAILED, "Disarm refused: flying (force with 21196)"
        self.armed = False
        return ACCEPTED, "disarmed in flight (forced)" if flying else "disarmed"

    def set_mode(self, mode: Mode) -> bool:
        """Switch mode; True if it changed."""
        changed = mode != self.mode
        self.mode = mode
        return changed

    # -- crash, ground and landed state ---------------------------------------------------------
    def check_crash(
        self, height_above_home_m: float, speed_mps: float, crash_agl_m: float, expect_ground: bool = False
    ) -> bool:
        """True once, when an armed aircraft that was airborne comes down at or below ``crash_agl_m``
        above home (the ground is flat at home altitude) and either stops (inertial ``speed_mps``
        below :data:`REST_SPEED_MPS`) where no landing was flown (``expect_ground``: a landing's
        roll-out, or waiting for a launch) or stops by an impact (:data:`IMPACT_DROP_MPS` lost in
        one tick: the plant puts a crashed aircraft down at rest at once). It is disarmed now."""
        impact = self._last_speed_mps is not None and self._last_speed_mps - speed_mps >= IMPACT_DROP_MPS
        self._last_speed_mps = speed_mps
        if not self.armed or self.crashed or not self.airborne or height_above_home_m > crash_agl_m:
            return False
        if speed_mps >= REST_SPEED_MPS or (expect_ground and not impact):
            return False
        self.crashed = True
        self.armed = False
        return True

    def track_ground(self, height_above_home_m: float, speed_mps: float, crash_agl_m: float) -> None:
        """Airborne above :data:`AIRBORNE_M`; on the ground once at rest at or below ``crash_agl_m``;
        the first estimate decides by its speed in between."""
        if height_above_home_m > AIRBORNE_M:
            self.airborne = True
        elif speed_mps < REST_SPEED_MPS and height_above_home_m <= crash_agl_m:
            self.airborne = False
        elif self.airborne is None:
            self.airborne = speed_mps >= REST_SPEED_MPS

    def landed_state(self, phase: Phase | None, has_estimate: bool) -> int:
        """MAV_LANDED_STATE from the take-off or landing ``phase`` flown (None: neither) and whether
        the aircraft is airborne."""
        if self.crashed:
            return mav.MAV_LANDED_STATE_ON_GROUND
        if not has_estimate or self.airborne is None:
            return mav.MAV_LANDED_STATE_UNDEFINED
        if phase in TAKING_OFF and self.armed:
            return mav.MAV_LANDED_STATE_TAKEOFF
        if phase in LANDING:
            return mav.MAV_LANDED_STATE_LANDING
        if phase is Phase.LANDED or not self.airborne:
            return mav.MAV_LANDED_STATE_ON_GROUND
        return mav.MAV_LANDED_STATE_IN_AIR

    # -- GCS loss ------------------------------------------------------------------------------
    def gcs_heartbeat(self, wall_s: float) -> None:
        self._gcs_last_s = wall_s
        self._gcs_failsafe = False

    def check_gcs(self, wall_s: float, enabled: bool, timeout_s: float, action: int) -> Mode | None:
        """The mode the GCS-loss failsafe switches to now, or None. Fires once per loss, only while
        armed and only after a GCS has been heard at all (a pymavlink script without heartbeats
        never trips it)."""
        if not enabled or not self.armed or self._gcs_last_s is None or self._gcs_failsafe:
            return None
        if wall_s - self._gcs_last_s < timeout_s:
            return None
        self._gcs_failsafe = True
        return GCS_LOSS_ACTIONS.get(action)

    # -- plant silence -------------------------------------------------------------------------
    def set_plant(self, ok: bool) -> bool:
        """The plant link is up (a tick came) or lost; True if that changed."""
        changed = ok != self.plant_ok
        self.plant_ok = ok
        return changed

    def plant_connected(self, wall_s: float) -> None:
        self._plant_connected_at = wall_s
        self._plant_ticks_at_connect = self._plant_ticks
        self._plant_last_rx_s = wall_s

    def plant_heard(self, wall_s: float, ticks: int) -> None:
        """Bytes came from the plant at ``wall_s``, closing ``ticks`` ticks."""
        self._plant_last_rx_s = wall_s
        self._plant_ticks += ticks

    def check_plant(self, wall_s: float, timeout_s: float, tick_owed: bool) -> PlantVerdict | None:
        """The plant-silence failsafe on a connected link. ``tick_owed``: the autopilot has answered
        and waits for the next tick (silence counts only then: a held plant is quiet by design)."""
        if self._plant_ticks == self._plant_ticks_at_connect:
            if wall_s - self._plant_connected_at > 2 * timeout_s + 3:
                return PlantVerdict.NOT_A_PLANT  # connected, but no tick ever came
            return None
        if tick_owed and self.plant_ok and wall_s - self._plant_last_rx_s > timeout_s:
            return PlantVerdict.LOST
        return None


# -- requests the commander answers (routed by autopilot/requests.py) --------------------------
# Each takes the vehicle (autopilot.requests.RequestContext), the link id and the typed request
# (autopilot/mavlink/requests.py) and returns the MAV_RESULT.


def request_mode(vehicle, mode: int) -> int:
    """Switch to ``mode`` unless it is already flown (AUTO again restarts a complete mission)."""
    if mode == Mode.AUTO and not vehicle.store.items:
        vehicle.statustext("AUTO: no mission")
        return DENIED
    if mode != vehicle.commander.mode or mode == Mode.AUTO and vehicle.navigator.mission.complete:
        vehicle.switch(mode)
    return ACCEPTED


def arm(vehicle, link: int, r) -> int:
    commander = vehicle.commander
    if r.arm:
        result, text = commander.arm(vehicle.health(), r.force)
    else:
        result, text = commander.disarm(flying=_flying(vehicle), force=r.force)
    if text:
        vehicle.statustext(text, mav.MAV_SEVERITY_WARNING if result else mav.MAV_SEVERITY_INFO)
        if result == ACCEPTED:
            vehicle.heartbeat_now()
            if commander.armed:
                # the flight starts now (the plant clock was held while disarmed): anchor the
                # mode's path at the aircraft's state now, so the flight does not depend on when
                # the mode was chosen relative to the plant's first tick
                vehicle.switch(commander.mode)
    return result


def _flying(vehicle) -> bool:
    """In the air, or sliding after a touchdown (not yet at rest on the ground)."""
    return bool(vehicle.commander.airborne)


def set_mode(vehicle, link: int, r) -> int:
    return request_mode(vehicle, r.mode)


def mission_start(vehicle, link: int, r) -> int:
    items = vehicle.store.items
    if not items:
        vehicle.statustext("MISSION_START: no mission")
        return DENIED
    if r.first is not None and r.first >= len(items):
        vehicle.statustext(f"MISSION_START: first item {r.first} beyond the mission")
        return DENIED
    if vehicle.commander.mode == Mode.AUTO and r.first is None:
        return ACCEPTED  # already flying it: a retry or MAVSDK's second step
    if r.first is not None:
        vehicle.set_current(r.first)
    return request_mode(vehicle, Mode.AUTO)


def rtl(vehicle, link: int, r) -> int:
    return request_mode(vehicle, Mode.RTL)


def takeoff(vehicle, link: int, r) -> int:
    if r.alt_m is not None:
        try:
            vehicle.params.set("TKOFF_ALT", r.alt_m)
        except ValueError as exc:
            vehicle.statustext(f"NAV_TAKEOFF: {exc}")
            return DENIED
    return request_mode(vehicle, Mode.TAKEOFF)


def land(vehicle, link: int, r) -> int:
    """MAV_CMD_NAV_LAND (MAVSDK ``action.land``): fly the mission's landing sequence from its nearest
    DO_LAND_START if it has one (as ArduPlane does), else the LAND mode (straight ahead)."""
    if not vehicle.commander.airborne:
        vehicle.statustext("NAV_LAND: on the ground already")
        return DENIED
    if any(it.command == mav.MAV_CMD_DO_LAND_START for it in vehicle.store.items):
        from autopilot.navigator.requests import land_start

        return land_start(vehicle, link, r)
    return request_mode(vehicle, Mode.LAND)


# -- the battery failsafe (its levels decided by autopilot/battery.py) -------------------------------
def battery_failsafe(vehicle, level) -> None:
    """The battery just reached ``level`` (autopilot.battery.Level LOW or CRITICAL): ArduPilot's text
    once, then, armed and in the air, the level's action (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT): RTL that
    lands at home; land (straight ahead where it is, or at home when home is within one approach run,
    autopilot/navigator/rtl.py); terminate. A landing already flown is kept. From now on every RTL
    lands at home, whatever enters it (a fence breach's recovery, the GCS-loss failsafe, an operator:
    :attr:`autopilot.navigator.rtl.RtlMode.battery_low`), whatever the action."""
    from autopilot.battery import ACTION_LAND, ACTION_NAMES, ACTION_RTL, ACTION_TERMINATE, Level
    from autopilot.navigator.rtl import approach_run_m

    critical = level is Level.CRITICAL
    severity = mav.MAV_SEVERITY_CRITICAL if critical else mav.MAV_SEVERITY_WARNING
    vehicle.statustext(vehicle.battery.text(level), severity)
    rtl = vehicle.navigator.modes[Mode.RTL]
    rtl.battery_low = True  # the level stays (autopilot/battery.py): so does the landing at home
    action = int(vehicle.params["BATT_FS_CRT_ACT" if critical else "BATT_FS_LOW_ACT"])
    commander = vehicle.commander
    if action not in ACTION_NAMES or action == 0 or not commander.armed or not commander.airborne:
        return
    homing = commander.mode == Mode.RTL and rtl.autoland
    if vehicle.phase in LANDING or rtl.landing_begun:
        return  # on the way down already: that landing is the one to finish
    if action == ACTION_TERMINATE:
        vehicle.terminate_flight()
        return
    s = vehicle.estimate.state
    near_home = (s.north_m**2 + s.east_m**2) ** 0.5 <= approach_run_m(vehicle.params)
    if action == ACTION_RTL or near_home:
        if not homing:
            vehicle.statustext("battery failsafe: RTL, landing at home", severity)
            vehicle.switch(Mode.RTL)
        return
    if action == ACTION_LAND and commander.mode != Mode.LAND:
        vehicle.statustext("battery failsafe: landing here", severity)
        vehicle.switch(Mode.LAND)
