"""Flight-mode names <-> HEARTBEAT custom_mode numbers, per autopilot identity (pure).

ArduPilot Plane numbers (autopilot = 3) and the PX4 main/sub-mode layout (autopilot = 12), as
ArduPlane's mode numbers and PX4's px4_custom_mode.h define them. Names are upper case; PX4 modes
also answer to the Plane-style names a user is likely to type (AUTO = MISSION, LOITER = HOLD).
"""

from __future__ import annotations

from gcs.mavlink import mavlink

ARDUPLANE_MODES: dict[str, int] = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "STABILIZE": 2,
    "TRAINING": 3,
    "ACRO": 4,
    "FBWA": 5,
    "FBWB": 6,
    "CRUISE": 7,
    "AUTOTUNE": 8,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "TAKEOFF": 13,
    "GUIDED": 15,
}


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


PX4_MODES: dict[str, int] = {
    "MANUAL": _px4(1),
    "ALTCTL": _px4(2),
    "POSCTL": _px4(3),
    "ACRO": _px4(5),
    "OFFBOARD": _px4(6),
    "STABILIZED": _px4(7),
    "TAKEOFF": _px4(4, 2),
    "LOITER": _px4(4, 3),
    "MISSION": _px4(4, 4),
    "RTL": _px4(4, 5),
    "LAND": _px4(4, 6),
}
_PX4_ALIASES = {"AUTO": "MISSION", "HOLD": "LOITER"}


class UnknownMode(ValueError):
    """A mode name the vehicle's identity does not have; the message names it and the choices."""


def mode_table(autopilot: int) -> dict[str, int]:
    """The name -> custom_mode table for a HEARTBEAT ``autopilot`` value."""
    return PX4_MODES if autopilot == mavlink.MAV_AUTOPILOT_PX4 else ARDUPLANE_MODES


def check_mode_name(name: str) -> None:
    """UnknownMode unless ``name`` is a mode of some identity (checked before connecting; the
    vehicle's own identity is checked by :func:`mode_number` once it is known)."""
    key = name.upper()
    if key not in ARDUPLANE_MODES and _PX4_ALIASES.get(key, key) not in PX4_MODES:
        known = sorted(set(ARDUPLANE_MODES) | set(PX4_MODES) | set(_PX4_ALIASES))
        raise UnknownMode(f"unknown mode {name!r}; modes are {', '.join(known)}")


def mode_number(name: str, autopilot: int) -> int:
    """custom_mode for ``name`` under identity ``autopilot``; raises :class:`UnknownMode`."""
    key = name.upper()
    table = mode_table(autopilot)
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        key = _PX4_ALIASES.get(key, key)
    if key not in table:
        raise UnknownMode(f"unknown mode {name!r}; this vehicle knows {', '.join(table)}")
    return table[key]


def mode_name(custom_mode: int, autopilot: int) -> str:
    """Human name of ``custom_mode`` (``MODE(n)`` when the table does not have it)."""
    table = mode_table(autopilot)
    for name, number in table.items():
        if number == custom_mode:
            return name
    return f"MODE({custom_mode})"
