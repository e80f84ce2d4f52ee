"""The geofence guard: the stored fence and rally points placed at home, breach tracking, and what a
breach asks of the vehicle.

The vehicle owns one :class:`FenceGuard` over its fence and rally stores (autopilot/mission/
fence_store.py). Each guidance step :meth:`FenceGuard.step` checks the aircraft against the fence
(autopilot/fence.py) while FENCE_ENABLE is set and hands the situation to :func:`respond`, a pure
function of the breach and FENCE_ACTION that returns a :class:`FenceStep`: the status texts and the
:class:`Response` (none, RTL, GUIDED to a target, back to the mode before the breach), which the
vehicle applies (:meth:`autopilot.vehicle.Vehicle.apply_fence`). The rules are ArduPlane's
(Plane::fence_check): nothing while disarmed or in the final stage of a landing; no new action while
the aircraft flies the mode a breach chose (its "fence recovery"); FENCE_ACTION 1 is RTL (to the
nearest rally point, else home: autopilot/navigator/rtl.py), 6 and 7 GUIDED to the fence's return
point (7 leaves the throttle to the pilot, and there is no pilot here: flown as 6), 0 and the values
Plane ignores (2-5, Copter and Rover actions) report only; disabling the fence during a GUIDED
recovery goes back to the mode before it. What the guard tracks is reported as
:class:`autopilot.mavlink.telemetry.FenceReport` (SYS_STATUS, FENCE_STATUS). Pure: positions and HIL
time come in.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from autopilot.fence import Limits, Placed, breach_type, breaches, describe, place
from autopilot.mavlink.telemetry import FenceReport
from autopilot.mission.fence_store import FenceStore, RallyStore, rally_points_ned
from autopilot.modes import Mode
from mavwire.dialect import mav

#: ArduPilot's FENCE_MARGIN default (m): the GUIDED return altitude's limits lie this far inside
#: FENCE_ALT_MIN / FENCE_ALT_MAX
ALT_MARGIN_M = 2.0


class FenceAction(enum.IntEnum):
    """FENCE_ACTION values, ArduPilot's AC_Fence::Action."""

    REPORT_ONLY = 0
    RTL_AND_LAND = 1  # Plane: RTL
    ALWAYS_LAND = 2  # 2-5: Copter and Rover actions; Plane's fence_check reports only
    SMART_RTL = 3
    BRAKE = 4
    SMART_RTL_OR_LAND = 5
    GUIDED = 6  # GUIDED to the return point
    GUIDED_THROTTLE_PASS = 7  # the same, the pilot keeping the throttle


#: the actions whose response is GUIDED, and after which disabling the fence restores the mode before
GUIDED_ACTIONS = frozenset({FenceAction.GUIDED, FenceAction.GUIDED_THROTTLE_PASS})


class Response(enum.Enum):
    NONE = "none"
    RTL = "rtl"
    GUIDED = "guided"  # to FenceStep.target
    PREVIOUS_MODE = "previous mode"  # back to FenceStep.mode, the mode before the breach


@dataclass(frozen=True, slots=True)
class FenceStep:
    """What one fence check asks of the vehicle: status texts as (text, MAV_SEVERITY) and a response;
    ``target``: GUIDED's (north, east, altitude above home) m; ``mode``: PREVIOUS_MODE's mode."""

    texts: tuple[tuple[str, int], ...] = ()
    response: Response = Response.NONE
    target: tuple[float, float, float] | None = None
    mode: Mode | None = None


@dataclass(frozen=True, slots=True)
class Situation:
    """The aircraft at a fence check: FENCE_ENABLE set, armed, ``recovering`` (flying the mode a breach
    chose), ``final_landing`` (flare or roll-out), where (north, east, altitude above home) m, the
    mode flown before the breach's response (None: no recovery), and ``battery_homing`` (the RTL of a
    low battery, landing at home: autopilot/navigator/rtl.py)."""

    enabled: bool
    armed: bool
    recovering: bool
    final_landing: bool
    north_m: float
    east_m: float
    alt_m: float
    mode_before: Mode | None = None
    recovery_mode: Mode | None = None
    battery_homing: bool = False


def respond(
    new_bits: int,
    cleared: bool,
    action: int,
    at: Situation,
    guided_target: tuple[float, float, float] | None = None,
) -> FenceStep:
    """What a fence check's outcome asks for: ``new_bits`` the FENCE_TYPE bits just breached,
    ``cleared`` the breach just ended, ``action`` FENCE_ACTION, ``at`` the situation, ``guided_target``
    where a GUIDED response flies ((north, east, altitude above home) m, needed only then)."""
    if not at.enabled:
        if at.recovering and at.recovery_mode is Mode.GUIDED and at.mode_before is not None:
            return FenceStep(response=Response.PREVIOUS_MODE, mode=at.mode_before)
        return FenceStep()
    # the way back inside is told even during a recovery (ArduPlane keeps quiet then)
    texts = (("fence breach cleared", mav.MAV_SEVERITY_INFO),) if cleared and at.armed else ()
    if not new_bits or not at.armed or at.final_landing or at.recovering:
        return FenceStep(texts)
    where = f"N{at.north_m:.0f} E{at.east_m:.0f} alt {at.alt_m:.0f} m"
    texts += ((f"fence breached: {describe(new_bits)} at {where}", mav.MAV_SEVERITY_CRITICAL),)
    if at.battery_homing:
        return FenceStep(texts)  # told, not flown: a low pack cannot afford a detour from the landing
    if action == FenceAction.RTL_AND_LAND:
        return FenceStep(texts, Response.RTL)
    if action in GUIDED_ACTIONS and guided_target is not None:
        return FenceStep(texts, Response.GUIDED, guided_target)
    return FenceStep(texts)


def return_altitude(params) -> float:
    """ArduPlane's altitude above home (m) for a GUIDED fence return: FENCE_RET_ALT when set, else
    half way between the altitude limits (each ALT_MARGIN_M inside), else RTL_ALT if they leave no
    room."""
    if params["FENCE_RET_ALT"] > 0:
        return params["FENCE_RET_ALT"]
    low, high = params["FENCE_ALT_MIN"] + ALT_MARGIN_M, params["FENCE_ALT_MAX"] - ALT_MARGIN_M
    return params["RTL_ALT"] if low >= high else (low + high) / 2.0


def return_point(placed: Placed | None) -> tuple[float, float] | None:
    """The fence's return point (north, east) m: the uploaded one, else the middle of the first
    inclusion polygon's bounding box (ArduPilot's AC_PolyFence_loader::get_return_point), else None."""
    if placed is None:
        return None
    if placed.return_point is not None:
        return placed.return_point
    if not placed.inclusion_polygons:
        return None
    ns = [n for n, _ in placed.inclusion_polygons[0]]
    es = [e for _, e in placed.inclusion_polygons[0]]
    return ((min(ns) + max(ns)) / 2.0, (min(es) + max(es)) / 2.0)


class FenceGuard:
    """The fence and rally points in the home frame (placed again when either or home changes) and
    the breach record: breached checks (FENCE_TYPE bits), count, last type and time."""

    def __init__(self, fence: FenceStore, rally: RallyStore) -> None:
        self.fence = fence
        self.rally = rally
        self._placed: tuple[object, Placed | None] = (None, None)
        self._rally: tuple[object, tuple] = (None, ())
        self.breached_bits = 0
        self.breach_count = 0
        self.last_type = mav.FENCE_BREACH_NONE
        self.last_time_ms = 0
        # the mode a breach's response chose while it is flown, and the mode before it
        self._recovery_mode: Mode | None = None
        self._mode_before: Mode | None = None

    def placed(self, frame) -> Placed | None:
        """The fence's zones in the home ``frame`` (None before home is known)."""
        if frame is None:
            return None
        key = (self.fence.version, frame)
        if self._placed[0] != key:
            self._placed = (key, place(self.fence.zones, frame))
        return self._placed[1]

    def rally_points(self, frame, rtl_alt_m: float) -> tuple[tuple[float, float, float], ...]:
        """Rally points as (north, east, altitude above home) m in ``frame`` (none before home)."""
        if frame is None:
            return ()
        key = (self.rally.version, frame, rtl_alt_m)
        if self._rally[0] != key:
            self._rally = (key, rally_points_ned(self.rally.items, frame, rtl_alt_m))
        return self._rally[1]

    def report(self, params, frame) -> FenceReport | None:
        """The fence for telemetry; None when no check would run (no fence)."""
        if not Limits.from_params(params).any_check(self.placed(frame)):
            return None
        return FenceReport(
            params["FENCE_ENABLE"] == 1,
            self.breached_bits != 0,
            self.breach_count,
            self.last_type,
            self.last_time_ms,
        )

    def check(
        self, params, frame, north_m: float, east_m: float, alt_m: float, time_s: float
    ) -> tuple[int, bool]:
        """Check the aircraft at (north, east, altitude above home) m: (FENCE_TYPE bits newly
        breached, True when a breach just ended). Disabled, nothing is breached."""
        if params["FENCE_ENABLE"] != 1 or frame is None:
            self.breached_bits = 0
            return 0, False
        now = breaches(self.placed(frame), Limits.from_params(params), north_m, east_m, alt_m)
        new = now & ~self.breached_bits
        cleared = bool(self.breached_bits) and not now
        self.breached_bits = now
        if new:
            self.breach_count += 1
            self.last_type = breach_type(now)
            self.last_time_ms = int(time_s * 1000)
        return new, cleared

    def guided_target(self, params, frame, here: tuple[float, float]) -> tuple[float, float, float]:
        """Where a GUIDED breach action flies, (north, east, altitude above home) m, as ArduPlane:
        FENCE_RET_RALLY 1, the nearest rally point at its altitude, else home at RTL_ALT; otherwise the
        return point (:func:`return_point`, else home) at :func:`return_altitude`."""
        if params["FENCE_RET_RALLY"] == 1:
            rally = self.rally_points(frame, params["RTL_ALT"])
            return nearest(rally, here) if rally else (0.0, 0.0, params["RTL_ALT"])
        point = return_point(self.placed(frame)) or (0.0, 0.0)
        return (*point, return_altitude(params))

    def step(
        self,
        params,
        frame,
        state,
        armed: bool,
        mode: Mode,
        final_landing: bool,
        battery_homing: bool = False,
    ) -> FenceStep:
        """One guidance step's fence check of the aircraft at ``state`` (an estimate's state: north,
        east, altitude above home, time) flying ``mode``: the breach record updated, the response
        (:func:`respond`; ``final_landing`` and ``battery_homing`` as in :class:`Situation`). A mode
        other than the one a breach chose ends that recovery."""
        if mode != self._recovery_mode:
            self._recovery_mode = self._mode_before = None
        here = (state.north_m, state.east_m)
        new, cleared = self.check(params, frame, *here, state.altitude_m, state.time_s)
        at = Situation(
            params["FENCE_ENABLE"] == 1,
            armed,
            self._recovery_mode is not None,
            final_landing,
            *here,
            state.altitude_m,
            self._mode_before,
            self._recovery_mode,
            battery_homing,
        )
        target = self.guided_target(params, frame, here) if new else None
        return respond(new, cleared, int(params["FENCE_ACTION"]), at, target)

    def recovery(self, mode: Mode, before: Mode) -> None:
        """A breach's response switched from ``before`` to ``mode``: the recovery lasts while ``mode``
        is flown."""
        self._recovery_mode, self._mode_before = mode, before


def nearest(points, here: tuple[float, float]):
    """The point of ``points`` ((north, east, ...) m) nearest to ``here`` (north, east) m."""
    return min(points, key=lambda p: (p[0] - here[0]) ** 2 + (p[1] - here[1]) ** 2)


def fence_enable(vehicle, link: int, r) -> int:
    """DO_FENCE_ENABLE (MAVProxy's ``fence enable``): FENCE_ENABLE set for this run (not saved), as
    ArduPilot does; its PARAM_VALUE goes to every link so ground stations' parameter lists follow."""
    vehicle.params.set("FENCE_ENABLE", 1 if r.enable else 0)
    vehicle.send(vehicle.paramproto.value_msg("FENCE_ENABLE"))
    vehicle.statustext("fence enabled" if r.enable else "fence disabled", mav.MAV_SEVERITY_INFO)
    return mav.MAV_RESULT_ACCEPTED
