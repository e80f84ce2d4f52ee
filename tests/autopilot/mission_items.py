"""Mission items for the pure-core tests, placed around one home."""

from __future__ import annotations

import math

from autopilot.geo import LocalFrame
from mavwire.mission import MissionItem

FRAME = LocalFrame(45.0, 8.0, 100.0)


def wp(seq, north, east, alt=100.0, radius=10.0, cmd=16):
    """A MISSION_ITEM_INT (frame 3: relative) ``north``, ``east`` m from home."""
    lat, lon, _ = FRAME.to_geodetic(north, east, 0.0)
    return MissionItem(
        seq, 3, cmd, 0, 1, 0.0, radius, 0.0, math.nan, int(round(lat * 1e7)), int(round(lon * 1e7)), alt
    )
