"""The mission run: which item is current, running each through its command handler.

Modelled on ArduPilot's AP_Mission: one list, one current index; NAV items are flown (their
handler's start, then verify each guidance step until done), DO items run at once when the sequence
reaches them. With a home slot (the ArduPilot identity) seq 0 is home: it may be current, but it is
never flown or run, the mission goes on at seq 1 (PX4: seq 0 is an item like any other). Pure:
positions come in the home NED frame (north, east m; altitude m above home).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from autopilot.guidance import PathTarget
from autopilot.navigator.commands import handler_for
from autopilot.navigator.commands.base import DoEffects, NavCommand, NavItem, StepInput
from mavwire.dialect import mav
from mavwire.mission import is_nav


@dataclass
class MissionStep:
    """What one start or step of the run did: items reached (seq), whether the current item
    changed, completion (and whether the mission asked for RTL), DO effects and warnings."""

    reached: list[int] = field(default_factory=list)
    current_changed: bool = False
    complete: bool = False
    rtl: bool = False
    landed: bool = False  # completed by a landing come to rest (the vehicle disarms)
    effects: DoEffects = field(default_factory=DoEffects)
    warnings: list[str] = field(default_factory=list)


class MissionRun:
    """Runs the mission list (already placed in the home frame). ``home_slot``: seq 0 is home and
    is never flown (ArduPilot's rule)."""

    def __init__(self, home_slot: bool = False) -> None:
        self.home_slot = home_slot
        self.items: list[NavItem] = []
        self.seq = 0
        self.active = False
        self.complete = False
        self.prev_point: tuple[float, float] | None = None
        self.jumps_done: dict[int, int] = {}
        self._state = None
        self._started = False

    def load(self, nav_items: list[NavItem]) -> None:
        self.items = nav_items
        self.seq = 0
        self.active = False
        self.complete = False
        self.jumps_done.clear()
        self.prev_point = None

    def set_current(self, seq: int) -> int:
        """Jump to ``seq`` (clamped into the list); returns the seq now current."""
        self.seq = min(max(0, int(seq)), len(self.items) - 1) if self.items else 0
        self.complete = False
        self._begin_item()
        return self.seq

    def start(self, seq: int | None, here: tuple[float, float], alt: float) -> MissionStep:
        """Enter AUTO from ``seq`` (or from where it left off; from the beginning if complete)."""
        if seq is not None:
            self.seq = seq
        if self.complete:
            self.seq = seq or 0
            self.jumps_done.clear()
        self.complete = False
        self.active = True
        self.prev_point = here
        self._begin_item()
        out = MissionStep(current_changed=True)
        self._leave_home(out)
        self._run_do_items(out)
        return out

    def _leave_home(self, out: MissionStep) -> None:
        """On the home slot, go on at seq 1 (a mission of home alone is complete at once)."""
        if not self.home_slot or self.seq != 0 or self.complete or not self.items:
            return  # (no items: no mission placed yet, nothing to leave)
        if len(self.items) < 2:
            self.complete = out.complete = True
            return
        self.seq = 1
        out.current_changed = True
        self._begin_item()

    def _begin_item(self) -> None:
        self._state = None
        self._started = False

    def ahead(self, count: int = 8) -> tuple[tuple[float, float], ...]:
        """Positions of the waypoints that follow the current one (DO items skipped, stopping at
        any other NAV item or a DO_JUMP), so guidance can see the turns coming."""
        out = []
        for nav in self.items[self.seq + 1 :]:
            cmd = nav.item.command
            if cmd == mav.MAV_CMD_NAV_WAYPOINT:
                out.append(nav.point)
                if len(out) == count:
                    break
            elif is_nav(cmd) or cmd == mav.MAV_CMD_DO_JUMP:
                break
        return tuple(out)

    def step(self, step: StepInput) -> tuple[PathTarget | None, MissionStep]:
        """Advance the mission one guidance step; returns (target, or None if nothing to fly; what
        happened)."""
        out = MissionStep()
        if not self.active or self.complete or not self.items:
            return None, out
        self._leave_home(out)
        self._run_do_items(out)
        if self.complete:
            return None, out
        nav = self.items[self.seq]
        handler = handler_for(nav.item.command)
        if not isinstance(handler, NavCommand):
            # validation refuses NAV commands without a handler: only an unregistered one lands here
            self._advance(out, step.position)
            return None, out
        if not self._started:
            self._state, self._started = handler.start(self, nav, step), True
        verdict = handler.verify(self, nav, self._state, step)
        if verdict.done:
            if verdict.finish == "rtl":
                out.reached.append(self.seq)
                self.complete = out.complete = out.rtl = True
            else:
                out.landed = verdict.finish == "landed"
                self._advance(out, verdict.next_leg_from, end=verdict.finish in ("end", "landed"))
        return verdict.target, out

    def _advance(self, out: MissionStep, reached_point, end: bool = False) -> None:
        out.reached.append(self.seq)
        self.prev_point = reached_point
        if end or self.seq + 1 >= len(self.items):
            self.complete = out.complete = True
            return
        self.seq += 1
        out.current_changed = True
        self._begin_item()
        self._run_do_items(out)

    def _run_do_items(self, out: MissionStep) -> None:
        """Run DO items at the current position in the list until a NAV item is current."""
        guard = 0
        while not self.complete and self.items and not is_nav(self.items[self.seq].item.command):
            guard += 1
            if guard > 4 * len(self.items) + 10:
                out.warnings.append("mission: DO_JUMP loop without a NAV item, mission stopped")
                self.complete = out.complete = True
                return
            it = self.items[self.seq].item
            handler = handler_for(it.command)
            jump = handler.run(self, self.seq, it, out.effects) if handler is not None else None
            out.reached.append(self.seq)
            if jump is not None:
                self.seq = jump
                out.current_changed = True
                self._begin_item()
                self._leave_home(out)
                continue
            if self.seq + 1 >= len(self.items):
                self.complete = out.complete = True
                return
            self.seq += 1
            out.current_changed = True
