"""The one place the ground side imports pymavlink.

MAVLink 2 throughout (docs/hil-link.md): pymavlink picks its wire version from the ``MAVLINK20``
environment variable at import time, so it is set here before ``mavutil`` is first imported, and every
module of ``gcs`` takes ``mavutil`` and ``mavlink`` (the message classes and constants) from here.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink

__all__ = ["mavutil", "mavlink"]
