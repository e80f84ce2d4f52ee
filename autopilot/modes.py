"""Flight modes and their wire encodings under the two vehicle identities.

Internally a mode is its ArduPlane custom-mode number; the PX4
identity maps each one to PX4's main/sub mode layout (custom_mode bits 16-23 main, 24-31 sub).
"""

from __future__ import annotations

import enum


class Mode(enum.IntEnum):
    """Flight modes, numbered as ArduPlane numbers them."""

    MANUAL = 0
    FBWA = 5
    LAND = 9  # ArduPlane has no number for a fixed-wing landing mode; 9 is unused there
    AUTO = 10
    RTL = 11
    LOITER = 12
    TAKEOFF = 13
    GUIDED = 15


class Identity(enum.Enum):
    ARDUPILOT = "ardupilot"
    PX4 = "px4"


#: MAV_AUTOPILOT value in HEARTBEAT
AUTOPILOT_ID = {Identity.ARDUPILOT: 3, Identity.PX4: 12}

_PX4_MAIN_AUTO = 4
#: mode -> (PX4 main mode, PX4 sub mode). GUIDED has no PX4 equivalent: PX4 shows it as AUTO.LOITER
#: (DO_REPOSITION under PX4 is a Hold at the new position).
_PX4 = {
    Mode.MANUAL: (1, 0),
    Mode.FBWA: (7, 0),
    Mode.AUTO: (_PX4_MAIN_AUTO, 4),
    Mode.RTL: (_PX4_MAIN_AUTO, 5),
    Mode.LOITER: (_PX4_MAIN_AUTO, 3),
    Mode.TAKEOFF: (_PX4_MAIN_AUTO, 2),
    Mode.LAND: (_PX4_MAIN_AUTO, 6),
    Mode.GUIDED: (_PX4_MAIN_AUTO, 3),
}
_PX4_REVERSE = {v: k for k, v in _PX4.items() if k is not Mode.GUIDED}
_PX4_REVERSE[(2, 0)] = Mode.FBWA  # ALTCTL
_PX4_REVERSE[(3, 0)] = Mode.FBWA  # POSCTL


def custom_mode(mode: Mode, identity: Identity) -> int:
    """HEARTBEAT custom_mode for ``mode``."""
    if identity is Identity.ARDUPILOT:
        return int(mode)
    main, sub = _PX4.get(mode, _PX4[Mode.GUIDED])  # a registered mode beyond these shows as GUIDED
    return (main << 16) | (sub << 24)


def decode_custom_mode(value: int, identity: Identity, flown=()) -> Mode | int | None:
    """Mode from a SET_MODE custom_mode value, or None if it names no mode we fly. ``flown``: the
    mode numbers the navigator has (a mode registered beyond :class:`Mode` is its bare number)."""
    if identity is Identity.ARDUPILOT:
        try:
            return Mode(int(value))
        except ValueError:
            return int(value) if int(value) in flown else None
    value = int(value)
    return _PX4_REVERSE.get(((value >> 16) & 0xFF, (value >> 24) & 0xFF))


def decode_do_set_mode(p1: float, p2: float, p3: float, identity: Identity) -> Mode | None:
    """Mode from MAV_CMD_DO_SET_MODE params (p1 base_mode, p2 custom/main mode, p3 PX4 sub mode)."""
    if p2 != p2 or p2 < 0:  # NaN or negative: no mode named
        return None
    if identity is Identity.ARDUPILOT:
        return decode_custom_mode(int(p2), identity)
    sub = 0 if p3 != p3 else int(p3)
    main = int(p2)
    if main == _PX4_MAIN_AUTO and sub == 0:
        sub = 4  # "AUTO" with no sub mode means the mission
    return _PX4_REVERSE.get((main, sub))
