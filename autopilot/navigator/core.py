"""The navigator: the current mode's path target, the mission placed in the home frame, the
airspeed reference. Pure: the vehicle hands it the estimate and the mission store's items."""

from __future__ import annotations

import math

from autopilot.guidance import PathTarget
from autopilot.modes import Identity, Mode
from autopilot.navigator.base import Here, NavStep
from autopilot.navigator.commands import handler_for
from autopilot.navigator.commands.base import NavItem, StepInput
from autopilot.navigator.mission import MissionRun
from autopilot.navigator.registry import MODES
from autopilot.outputs import AuxOutputs
from mavwire.dialect import mav
from mavwire.mission import FRAME_GLOBAL, FRAME_RELATIVE, FRAME_TERRAIN


class Navigator:
    """``params``: the parameter store; ``camera``: the distance trigger mission items drive;
    ``outputs``: the auxiliary servos DO_SET_SERVO items set (autopilot/outputs.py)."""

    def __init__(self, params, camera, identity: Identity, outputs: AuxOutputs | None = None) -> None:
        self.params = params
        self.camera = camera
        self.outputs = outputs if outputs is not None else AuxOutputs()
        self.identity = identity
        self.modes = {MODES[name].number: MODES[name]() for name in MODES}
        self._names = {MODES[name].number: name.upper() for name in MODES}
        self.mission = MissionRun(home_slot=identity is Identity.ARDUPILOT)
        self.mission_started = False
        #: DO_CHANGE_SPEED's airspeed (m/s), or None for AIRSPEED_CRUISE
        self.speed_mps: float | None = None
        self.target: PathTarget | None = None
        #: rally points (north, east, altitude above home) m the vehicle keeps current; RTL flies to
        #: the nearest (autopilot/fence_guard.py places them)
        self.rally_points: tuple[tuple[float, float, float], ...] = ()
        self._loaded_version = -1

    # -- modes --------------------------------------------------------------------------------
    def mode_name(self, mode: int) -> str:
        return self._names[mode]

    def set_guided_target(self, north_m: float, east_m: float, alt_m: float) -> None:
        self.modes[Mode.GUIDED].target = (north_m, east_m, alt_m)

    def enter(self, mode: int, estimate) -> NavStep:
        """Switch to ``mode``'s path, anchored at ``estimate`` (None before the first one)."""
        if estimate is not None:
            s = estimate.state
            wind = (estimate.wind_ned[0], estimate.wind_ned[1])
            here = Here((s.north_m, s.east_m), s.altitude_m, s.course_rad, wind)
        else:
            here = Here((0.0, 0.0), self.params["RTL_ALT"], 0.0)
        step = self.modes[mode].enter(self, here)
        self.target = step.target
        return step

    def pause(self, estimate) -> NavStep:
        """Hold the mission (AUTO stays the mode), circling where the aircraft is."""
        s = estimate.state
        step = self.modes[Mode.AUTO].pause(self, Here((s.north_m, s.east_m), s.altitude_m, s.course_rad))
        self.target = step.target
        return step

    @property
    def paused(self) -> bool:
        return self.modes[Mode.AUTO].paused

    def step(self, mode: int, estimate) -> NavStep:
        """One guidance step of ``mode``; the caller keeps ``self.target`` unless the answer has one."""
        s = estimate.state
        return self.modes[mode].step(
            self,
            StepInput(
                (s.north_m, s.east_m),
                s.altitude_m,
                s.course_rad,
                s.time_s,
                self.params["WP_RADIUS"],
                self.params["WP_LOITER_RAD"],
                math.hypot(s.velocity_ned_mps[0], s.velocity_ned_mps[1]),
                self.params,
            ),
        )

    @property
    def airspeed_mps(self) -> float:
        return self.speed_mps or self.params["AIRSPEED_CRUISE"]

    # -- the mission --------------------------------------------------------------------------
    def sync(self, store, frame) -> bool:
        """Place a new mission of ``store`` in the home ``frame`` (a LocalFrame, None before home is
        known); True if one was loaded."""
        if store.version == self._loaded_version or frame is None:
            return False
        self._loaded_version = store.version
        self.mission.load(self._place(store.items, frame))
        self.mission_started = False
        return True

    def forget_mission(self) -> None:
        """Place the mission again at the next :meth:`sync` (home moved)."""
        self._loaded_version = -1

    def set_current(self, seq: int, mode: int, estimate) -> tuple[int, NavStep]:
        """Make ``seq`` current; in AUTO (with an estimate) fly it from here at once."""
        now = self.mission.set_current(seq)
        self.mission_started = True
        if mode == Mode.AUTO and estimate is not None:
            s = estimate.state
            from autopilot.navigator.auto import outcome

            return now, outcome(self, None, self.mission.start(now, (s.north_m, s.east_m), s.altitude_m))
        return now, NavStep()

    def mission_state(self, mode: int, has_items: bool) -> tuple[int, int]:
        """(MISSION_STATE, mission_mode) for MISSION_CURRENT (mission_mode 1 in AUTO, 2 suspended)."""
        if not has_items:
            return mav.MISSION_STATE_NO_MISSION, 0
        in_auto = mode == Mode.AUTO
        if self.mission.complete:
            return mav.MISSION_STATE_COMPLETE, 1 if in_auto else 0
        if not self.mission_started:
            return mav.MISSION_STATE_NOT_STARTED, 0
        if in_auto and not self.paused:
            return mav.MISSION_STATE_ACTIVE, 1
        return mav.MISSION_STATE_PAUSED, 2

    def _place(self, items, frame) -> list[NavItem]:
        """Mission items in the home frame: items without a position take the last one's; altitudes
        above home by the item's frame (RTL_ALT where a positional item gives none)."""
        out: list[NavItem] = []
        last = (0.0, 0.0)
        for it in items:
            handler = handler_for(it.command)
            positional = handler is not None and handler.positional
            if positional and not (it.x == 0 and it.y == 0):
                n, e, _ = frame.to_ned(it.lat_deg, it.lon_deg, frame.alt_m)
                last = (n, e)
            else:
                n, e = last
            if it.frame in FRAME_GLOBAL:
                alt = it.z - frame.alt_m
            elif it.frame in FRAME_RELATIVE or it.frame in FRAME_TERRAIN:
                alt = it.z
            else:
                alt = math.nan
            if positional and it.command != mav.MAV_CMD_NAV_TAKEOFF and not math.isfinite(alt):
                alt = self.params["RTL_ALT"]
            out.append(NavItem(it, n, e, alt))
        return out
