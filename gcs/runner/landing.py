"""Whether a flight ended landed, as the ground sees it: the vehicle reported LANDING, then
ON_GROUND (EXTENDED_SYS_STATE), and its last HEARTBEAT says disarmed."""

from __future__ import annotations

from collections.abc import Iterable

from mavwire.dialect import mav


def landed(messages: Iterable) -> bool:
    """True when the messages (in order) end on the ground after a landing, disarmed."""
    state, landing_seen, armed = mav.MAV_LANDED_STATE_UNDEFINED, False, None
    for msg in messages:
        kind = msg.get_type()
        if kind == "EXTENDED_SYS_STATE":
            state = msg.landed_state
            landing_seen = landing_seen or state == mav.MAV_LANDED_STATE_LANDING
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != mav.MAV_TYPE_GCS:
            armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
    return landing_seen and state == mav.MAV_LANDED_STATE_ON_GROUND and armed is False
