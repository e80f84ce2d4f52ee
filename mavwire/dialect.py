"""pymavlink's MAVLink 2 ``ardupilotmega`` dialect: message classes, enums and ids, for every package.

Imported straight from ``pymavlink.dialects.v20`` so the wire version never depends on the
``MAVLINK20`` environment variable or on which module happened to import ``mavutil`` first.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mav

__all__ = ["mav"]
