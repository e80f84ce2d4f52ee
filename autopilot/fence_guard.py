"""The geofence guard: the stored fence and rally points placed at home, breach tracking, the action.

The vehicle owns one :class:`FenceGuard` over its fence and rally stores (autopilot/mission/
fence_store.py). Each guidance step :func:`enforce` checks the aircraft against the fence
(autopilot/fence.py) while FENCE_ENABLE is set: a new breach is a CRITICAL status text and
FENCE_ACTION's action through the commander (RTL by default; the RTL flies to the nearest rally point
when there are any, autopilot/navigator/rtl.py), the way back inside an INFO text. What the guard
tracks is reported as :class:`autopilot.mavlink.telemetry.FenceReport` (SYS_STATUS, FENCE_STATUS).
Pure: positions and HIL time come in.
"""

from __future__ import annotations

from autopilot import commander
from autopilot.fence import Limits, Placed, breach_type, breaches, describe, place
from autopilot.mavlink.telemetry import FenceReport
from autopilot.mission.fence_store import FenceStore, RallyStore, rally_points_ned
from autopilot.modes import Mode
from mavwire.dialect import mav

#: FENCE_ACTION values (ArduPilot's AC_Fence): report only, and the two GUIDED ones; others fly RTL
ACTION_REPORT_ONLY = 0
ACTIONS_GUIDED = (6, 7)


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

    def guided_target(self, frame, rtl_alt_m: float, here: tuple[float, float]) -> tuple[float, float, float]:
        """Where a GUIDED breach action flies: the fence's return point, else the nearest rally point,
        else home; (north, east, altitude above home) m."""
        placed = self.placed(frame)
        if placed is not None and placed.return_point is not None:
            return (*placed.return_point, rtl_alt_m)
        rally = self.rally_points(frame, rtl_alt_m)
        if rally:
            return nearest(rally, here)
        return (0.0, 0.0, rtl_alt_m)


def nearest(points, here: tuple[float, float]):
    """The point of ``points`` ((north, east, ...) m) nearest to ``here`` (north, east) m."""
    return min(points, key=lambda p: (p[0] - here[0]) ** 2 + (p[1] - here[1]) ** 2)


def enforce(vehicle) -> None:
    """One guidance step's fence check on ``vehicle`` (its guard, estimate, params and commander)."""
    guard: FenceGuard = vehicle.fence
    estimate = vehicle.estimate
    if estimate is None:
        return
    s = estimate.state
    params = vehicle.params
    new, cleared = guard.check(params, vehicle.frame, s.north_m, s.east_m, s.altitude_m, s.time_s)
    if cleared:
        vehicle.statustext("fence breach cleared", mav.MAV_SEVERITY_INFO)
    if not new:
        return
    action = int(params["FENCE_ACTION"])
    vehicle.statustext(
        f"fence breached: {describe(new)} at N{s.north_m:.0f} E{s.east_m:.0f} alt {s.altitude_m:.0f} m",
        mav.MAV_SEVERITY_CRITICAL,
    )
    if action == ACTION_REPORT_ONLY or not vehicle.commander.armed:
        return
    if action in ACTIONS_GUIDED:
        target = guard.guided_target(vehicle.frame, params["RTL_ALT"], (s.north_m, s.east_m))
        vehicle.navigator.set_guided_target(*target)
        vehicle.switch(Mode.GUIDED)  # entered again even if already GUIDED: the target moved
        return
    commander.request_mode(vehicle, Mode.RTL)


def fence_enable(vehicle, link: int, r) -> int:
    """DO_FENCE_ENABLE (MAVProxy's ``fence enable``): FENCE_ENABLE set for this run (not saved), as
    ArduPilot does; its PARAM_VALUE goes to every link so ground stations' parameter lists follow."""
    vehicle.params.set("FENCE_ENABLE", 1 if r.enable else 0)
    vehicle.send(vehicle.paramproto.value_msg("FENCE_ENABLE"))
    vehicle.statustext("fence enabled" if r.enable else "fence disabled", mav.MAV_SEVERITY_INFO)
    return mav.MAV_RESULT_ACCEPTED
