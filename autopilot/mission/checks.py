"""Validation of an uploaded mission: each item by its command's handler, then the list as a whole.

Results are MAV_MISSION_RESULT values. A command without a handler is refused (UNSUPPORTED, the reason
naming the item): a DO command this vehicle would skip silently is as wrong in a mission as a NAV
command it cannot fly.
"""

from __future__ import annotations

from autopilot.navigator.commands import handler_for
from mavwire.dialect import mav
from mavwire.mission import MissionItem, is_nav

MAX_ITEMS = 2000


def check_item(item: MissionItem) -> tuple[int, str]:
    """Validate one item on its own. Returns (MAV_MISSION_RESULT, reason); reason is '' if accepted."""
    handler = handler_for(item.command)
    if handler is None:
        kind = "NAV command" if is_nav(item.command) else "command"
        return mav.MAV_MISSION_UNSUPPORTED, f"item {item.seq}: {kind} {item.command} is not supported"
    return handler.check(item)


def check_mission(items: list[MissionItem]) -> tuple[int, str]:
    """Validate a complete mission (each item, then the references between items)."""
    if len(items) > MAX_ITEMS:
        return mav.MAV_MISSION_NO_SPACE, f"{len(items)} items exceed the {MAX_ITEMS}-item store"
    for index, item in enumerate(items):
        if item.seq != index:
            return mav.MAV_MISSION_INVALID_SEQUENCE, f"item at position {index} has seq {item.seq}"
        result, reason = check_item(item)
        if result == mav.MAV_MISSION_ACCEPTED:
            handler = handler_for(item.command)
            if handler is not None:
                result, reason = handler.check_in_mission(index, items)
        if result != mav.MAV_MISSION_ACCEPTED:
            return result, reason
    return mav.MAV_MISSION_ACCEPTED, ""
