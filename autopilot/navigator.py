"""Mission execution: which item is active, when it is reached, what path guidance follows.

Pure: the vehicle hands it the mission (already in the home NED frame) and, each guidance step,
the position, altitude and HIL time; it answers with a path target and the events of that step.
Modelled on ArduPilot's AP_Mission: one list, one current index, NAV items fly, DO items run at
once when the sequence reaches them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.guidance import Line, Orbit
from autopilot.mission import items as mi
from autopilot.mission.items import MissionItem


@dataclass(frozen=True, slots=True)
class NavItem:
    """A mission item with its position in the home frame (north, east m; altitude m above home)."""

    item: MissionItem
    north_m: float
    east_m: float
    alt_m: float


@dataclass
class NavEvents:
    reached: list[int] = field(default_factory=list)
    current_changed: bool = False
    complete: bool = False
    rtl: bool = False
    camera_distance_m: float | None = None
    trigger_now: bool = False
    speed_mps: float | None = None
    messages: list[str] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class NavTarget:
    path: Line | Orbit
    alt_m: float


TAKEOFF_ALT_TOL_M = 3.0
LOITER_CAPTURE_M = 10.0


class Navigator:
    """Runs the mission list. ``default_radius_m`` and ``loiter_radius_m`` come from parameters."""

    def __init__(self) -> None:
        self.items: list[NavItem] = []
        self.seq = 0
        self.active = False
        self.complete = False
        self._leg_start: tuple[float, float] | None = None
        self._prev_point: tuple[float, float] | None = None
        self._jumps_done: dict[int, int] = {}
        self._loiter_angle = 0.0
        self._loiter_last_phase: float | None = None
        self._loiter_captured_s: float | None = None
        self._hold_point: tuple[float, float] | None = None
        self._hold_alt = 0.0
        self._course_hold: tuple[tuple[float, float], float] | None = None

    def load(self, nav_items: list[NavItem]) -> None:
        self.items = nav_items
        self.seq = 0
        self.active = False
        self.complete = False
        self._jumps_done.clear()
        self._prev_point = None

    def set_current(self, seq: int) -> int:
        """Jump to ``seq`` (clamped into the list); returns the seq now current."""
        if self.items:
            self.seq = min(max(0, int(seq)), len(self.items) - 1)
        else:
            self.seq = 0
        self.complete = False
        self._begin_item()
        return self.seq

    def start(self, seq: int | None, north: float, east: float, alt: float) -> NavEvents:
        """Enter AUTO from ``seq`` (or from where it left off; from the beginning if complete)."""
        if seq is not None:
            self.seq = seq
        if self.complete:
            self.seq = seq or 0
            self._jumps_done.clear()
        self.complete = False
        self.active = True
        self._prev_point = (north, east)
        self._begin_item()
        events = NavEvents(current_changed=True)
        self._run_do_items(events, (north, east), alt)
        return events

    def _begin_item(self) -> None:
        self._leg_start = None
        self._loiter_angle = 0.0
        self._loiter_last_phase = None
        self._loiter_captured_s = None
        self._hold_point = None
        self._course_hold = None

    # -- the step -----------------------------------------------------------------------------
    def step(
        self,
        north: float,
        east: float,
        alt: float,
        course_rad: float,
        time_s: float,
        default_radius_m: float,
        loiter_radius_m: float,
    ) -> tuple[NavTarget | None, NavEvents]:
        """Advance the mission one guidance step; returns (target or None if nothing to fly, events)."""
        events = NavEvents()
        if not self.active or self.complete or not self.items:
            return None, events
        p = (north, east)
        self._run_do_items(events, p, alt)
        if self.complete:
            return None, events
        nav = self.items[self.seq]
        cmd = nav.item.command
        if self._leg_start is None:
            self._leg_start = self._prev_point if self._prev_point is not None else p
        target_point = (nav.north_m, nav.east_m)
        if cmd in (mi.NAV_WAYPOINT, mi.NAV_LAND):
            radius = (
                nav.item.param2
                if math.isfinite(nav.item.param2) and nav.item.param2 > 0
                else default_radius_m
            )
            line = Line(self._leg_start, target_point, self._ahead())
            if _passed(line, p) or math.dist(p, target_point) <= radius * _turn_fraction(line):
                self._advance(events, target_point, p, alt, land=cmd == mi.NAV_LAND)
            return NavTarget(line, nav.alt_m), events
        if cmd == mi.NAV_TAKEOFF:
            if self._course_hold is None:
                self._course_hold = (p, course_rad)
            start, chi = self._course_hold
            ahead = (start[0] + 1000.0 * math.cos(chi), start[1] + 1000.0 * math.sin(chi))
            if alt >= nav.alt_m - TAKEOFF_ALT_TOL_M:
                self._advance(events, p, p, alt)
            return NavTarget(Line(start, ahead), nav.alt_m), events
        if cmd in (mi.NAV_LOITER_UNLIM, mi.NAV_LOITER_TURNS, mi.NAV_LOITER_TIME, mi.NAV_DELAY):
            if cmd == mi.NAV_DELAY:
                if self._hold_point is None:
                    self._hold_point, self._hold_alt = p, alt
                center, radius, ccw, alt_ref = self._hold_point, loiter_radius_m, False, self._hold_alt
            else:
                r = nav.item.param3
                radius = abs(r) if math.isfinite(r) and abs(r) >= 1.0 else loiter_radius_m
                ccw = math.isfinite(r) and r < 0
                center, alt_ref = target_point, nav.alt_m
            orbit = Orbit(center, radius, ccw)
            if self._loiter_done(cmd, nav.item, orbit, p, time_s):
                self._advance(events, center, p, alt)
            return NavTarget(orbit, alt_ref), events
        if cmd == mi.NAV_RETURN_TO_LAUNCH:
            events.reached.append(self.seq)
            events.rtl = True
            self.complete = True
            events.complete = True
            return None, events
        # nothing else reaches here: validation refuses NAV commands we cannot fly
        self._advance(events, p, p, alt)
        return None, events

    def _ahead(self, count: int = 8) -> tuple[tuple[float, float], ...]:
        """Positions of the waypoints that follow the current one (DO items skipped, stopping at
        any other NAV item), so guidance can see the turns coming."""
        out = []
        for nav in self.items[self.seq + 1 :]:
            cmd = nav.item.command
            if cmd == mi.NAV_WAYPOINT:
                out.append((nav.north_m, nav.east_m))
                if len(out) == count:
                    break
            elif mi.is_nav(cmd) or cmd == mi.DO_JUMP:
                break
        return tuple(out)

    def _loiter_done(self, cmd: int, item: MissionItem, orbit: Orbit, p, time_s: float) -> bool:
        dist = math.dist(p, orbit.center)
        if self._loiter_captured_s is None:
            if abs(dist - orbit.radius) > LOITER_CAPTURE_M and cmd != mi.NAV_DELAY:
                return False
            self._loiter_captured_s = time_s
        if cmd == mi.NAV_LOITER_UNLIM:
            return False
        if cmd in (mi.NAV_LOITER_TIME, mi.NAV_DELAY):
            return time_s - self._loiter_captured_s >= max(0.0, item.param1)
        phase = math.atan2(p[1] - orbit.center[1], p[0] - orbit.center[0])
        if self._loiter_last_phase is not None:
            step = (phase - self._loiter_last_phase + math.pi) % (2 * math.pi) - math.pi
            self._loiter_angle += abs(step)
        self._loiter_last_phase = phase
        return self._loiter_angle >= 2 * math.pi * item.param1

    def _advance(self, events: NavEvents, reached_point, p, alt: float, land: bool = False) -> None:
        events.reached.append(self.seq)
        self._prev_point = reached_point
        if land or self.seq + 1 >= len(self.items):
            self.complete = True
            events.complete = True
            return
        self.seq += 1
        events.current_changed = True
        self._begin_item()
        self._run_do_items(events, p, alt)

    def _run_do_items(self, events: NavEvents, p, alt: float) -> None:
        """Run DO items at the current position in the list until a NAV item is current."""
        guard = 0
        while not self.complete and self.items and not mi.is_nav(self.items[self.seq].item.command):
            guard += 1
            if guard > 4 * len(self.items) + 10:
                events.messages.append("mission: DO_JUMP loop without a NAV item, mission stopped")
                self.complete = True
                events.complete = True
                return
            it = self.items[self.seq].item
            if it.command == mi.DO_JUMP:
                done = self._jumps_done.get(self.seq, 0)
                repeat = int(it.param2) if math.isfinite(it.param2) else 0
                if repeat < 0 or done < repeat:
                    self._jumps_done[self.seq] = done + 1
                    events.reached.append(self.seq)
                    self.seq = int(it.param1)
                    events.current_changed = True
                    self._begin_item()
                    continue
            elif it.command == mi.DO_CHANGE_SPEED:
                if math.isfinite(it.param2) and it.param2 > 0:
                    events.speed_mps = it.param2
            elif it.command == mi.DO_SET_CAM_TRIGG_DIST:
                events.camera_distance_m = it.param1
                if math.isfinite(it.param3) and it.param3 == 1:
                    events.trigger_now = True
            events.reached.append(self.seq)
            if self.seq + 1 >= len(self.items):
                self.complete = True
                events.complete = True
                return
            self.seq += 1
            events.current_changed = True


def _passed(line: Line, p) -> bool:
    """True once ``p`` is beyond the perpendicular to the line through its end ``b``."""
    dn, de = line.b[0] - line.a[0], line.b[1] - line.a[1]
    return bool(dn or de) and (p[0] - line.b[0]) * dn + (p[1] - line.b[1]) * de > 0.0


def _turn_fraction(line: Line) -> float:
    """Share of the acceptance radius that applies at ``line.b``: |turn onto the next leg| / 90 deg,
    at most 1 (as ArduPilot's L1 turn distance). A waypoint the path runs straight through (a lane's
    start or end, where the camera switches) is reached where the aircraft passes it, not up to a
    radius early; the full radius applies where the path turns sharply or ends."""
    if not line.ahead:
        return 1.0
    leg = math.atan2(line.b[1] - line.a[1], line.b[0] - line.a[0])
    nxt = math.atan2(line.ahead[0][1] - line.b[1], line.ahead[0][0] - line.b[0])
    turn = abs((nxt - leg + math.pi) % (2.0 * math.pi) - math.pi)
    return min(1.0, turn / (math.pi / 2.0))
