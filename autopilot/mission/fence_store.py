"""The stored fence (mission type FENCE) and rally points (mission type RALLY).

Each store holds the accepted item list of its mission type and the checks of an upload of that
type; the mission protocol (autopilot/mavlink/mission.py) replaces a list only after a complete
upload passed :meth:`check_list`, so a refused or partial upload never touches what is stored.
Each is persisted atomically beside the mission file (``fence.json``, ``rally.json``), so a restarted
autopilot keeps its fence; a file that does not pass the checks is not loaded, and says why.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from autopilot.fence import Zones, check_fence_item, parse_fence
from autopilot.state_files import read_state, write_atomic
from mavwire.dialect import mav
from mavwire.mission import FRAME_GLOBAL, FRAME_RELATIVE, FRAME_TERRAIN, MissionItem

ACCEPTED = mav.MAV_MISSION_ACCEPTED
#: ArduPilot's RALLY_TOTAL limit is its storage; a field needs a few
MAX_RALLY_POINTS = 100
#: a rally altitude above home (m) beyond this is a unit mistake, not a place to loiter: MAVProxy
#: 1.8.75's `rally load` of a legacy "RALLY lat lon alt break_alt land_dir flags" file sends the
#: altitude times 1000 (pymavlink's MissionItemProtocol_Rally.load), which ArduPilot refuses as
#: MAV_MISSION_INVALID_PARAM7 beyond its int16 metres (32767) and stores as kilometres below that;
#: here every such altitude is refused, with the way out in the reason
MAX_RALLY_ALT_M = 10000.0


class _ItemList:
    """The accepted items of one mission type; ``version`` bumped on every replace. ``path``: the file
    to persist to, or None (in memory only)."""

    kind = ""

    def __init__(self, path: Path | None = None) -> None:
        self.path = path
        self.items: tuple[MissionItem, ...] = ()
        self.version = 0

    def check_list(self, items: list[MissionItem]) -> tuple[int, str]:
        raise NotImplementedError

    def load(self) -> str:
        """Read the persisted list; returns '' or a one-line reason it was not loaded."""
        if self.path is None:
            return ""
        text, problem = read_state(self.path)
        if text is None:
            return f"{self.kind} file {problem}" if problem else ""
        try:
            items = [MissionItem.from_dict(d) for d in json.loads(text)["items"]]
        except (ValueError, KeyError, TypeError, AttributeError, OverflowError, RecursionError) as exc:
            return f"{self.kind} file {self.path}: unreadable ({exc})"
        result, reason = self.check_list(items)
        if result != ACCEPTED:
            return f"{self.kind} file {self.path}: {reason}"
        self._install(items)
        return ""

    def replace(self, items: list[MissionItem]) -> None:
        """Install an already validated list (or [] to clear) and persist it."""
        self._install(items)
        if self.path is not None:
            record = {"format": f"cropwing-{self.kind}-1", "items": [i.to_dict() for i in items]}
            write_atomic(self.path, json.dumps(record, indent=1))

    def _install(self, items: list[MissionItem]) -> None:
        self.items = tuple(items)
        self.version += 1
        self._installed()

    def _installed(self) -> None:
        pass


class FenceStore(_ItemList):
    """The fence items and their :class:`~autopilot.fence.Zones`."""

    kind = "fence"

    def __init__(self, path: Path | None = None) -> None:
        super().__init__(path)
        self.zones = Zones()

    def check_item(self, item: MissionItem) -> tuple[int, str]:
        return check_fence_item(item)

    def check_list(self, items: list[MissionItem]) -> tuple[int, str]:
        result, reason, _ = parse_fence(items)
        return result, reason

    def _installed(self) -> None:
        _, _, zones = parse_fence(self.items)
        self.zones = zones or Zones()


class RallyStore(_ItemList):
    """The rally points (NAV_RALLY_POINT items: x, y latitude and longitude degE7, z altitude)."""

    kind = "rally"

    def check_item(self, item: MissionItem) -> tuple[int, str]:
        where = f"rally item {item.seq}"
        if item.command != mav.MAV_CMD_NAV_RALLY_POINT:
            return mav.MAV_MISSION_UNSUPPORTED, f"{where}: command {item.command} is not NAV_RALLY_POINT"
        if item.frame not in FRAME_GLOBAL | FRAME_RELATIVE | FRAME_TERRAIN:
            return mav.MAV_MISSION_UNSUPPORTED_FRAME, f"{where}: frame {item.frame} is not a global frame"
        if not -90.0 <= item.x * 1e-7 <= 90.0:
            return mav.MAV_MISSION_INVALID_PARAM5_X, f"{where}: latitude {item.x * 1e-7:g} outside [-90, 90]"
        if not -180.0 <= item.y * 1e-7 <= 180.0:
            return (
                mav.MAV_MISSION_INVALID_PARAM6_Y,
                f"{where}: longitude {item.y * 1e-7:g} outside [-180, 180]",
            )
        if not (math.isfinite(item.z) and abs(item.z) <= MAX_RALLY_ALT_M):
            return mav.MAV_MISSION_INVALID_PARAM7, (
                f"{where}: altitude {item.z:g} m is not a rally altitude (a legacy RALLY file's "
                "altitude x1000? load a QGC WPL 110 file, as MAVProxy's rally save writes)"
            )
        return ACCEPTED, ""

    def check_list(self, items: list[MissionItem]) -> tuple[int, str]:
        if len(items) > MAX_RALLY_POINTS:
            return mav.MAV_MISSION_NO_SPACE, f"{len(items)} rally points exceed {MAX_RALLY_POINTS}"
        for index, item in enumerate(items):
            if item.seq != index:
                return mav.MAV_MISSION_INVALID_SEQUENCE, f"rally item at position {index} has seq {item.seq}"
            result, reason = self.check_item(item)
            if result != ACCEPTED:
                return result, reason
        return ACCEPTED, ""


def rally_points_ned(items, frame, rtl_alt_m: float) -> tuple[tuple[float, float, float], ...]:
    """Rally points in the home frame: (north m, east m, altitude m above home). An altitude that is
    not above home (0 or below) is RTL_ALT, as an RTL to home would fly."""
    out = []
    for it in items:
        n, e, _ = frame.to_ned(it.lat_deg, it.lon_deg, frame.alt_m)
        alt = it.z - frame.alt_m if it.frame in FRAME_GLOBAL else it.z
        out.append((n, e, alt if alt > 0.0 else rtl_alt_m))
    return tuple(out)
