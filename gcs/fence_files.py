"""Fence and rally files as MAVProxy reads and writes them, to and from mission items.

Fence: MAVProxy's point file (one ``LAT LON`` line each: the return point, the polygon's vertices,
the first vertex again to close it; ``#`` comments), or a QGC WPL 110 file of fence items (what
MAVProxy's ``fence save`` writes). Rally: MAVProxy's ``RALLY LAT LON ALT BREAK_ALT LAND_DIR FLAGS``
lines (ALT in metres above home), or QGC WPL 110 of NAV_RALLY_POINT items. Items are
:class:`mavwire.mission.MissionItem` (x, y degrees * 1e7, z metres). Pure: text in, text out.
"""

from __future__ import annotations

import math

from mavwire.dialect import mav
from mavwire.mission import MissionItem

FENCE_COMMANDS = frozenset(
    {
        mav.MAV_CMD_NAV_FENCE_RETURN_POINT,
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
        mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    }
)
WPL_HEADER = "QGC WPL 110"


class FenceFileError(ValueError):
    """A fence or rally file that cannot be read; the message names the line."""


def _e7(value: float, what: str, number: int) -> int:
    if not math.isfinite(value):
        raise FenceFileError(f"line {number}: {what} {value!r} is not a number")
    return int(round(value * 1e7))


def _floats(fields: list[str], number: int) -> list[float]:
    try:
        return [float(v) for v in fields]
    except ValueError:
        raise FenceFileError(f"line {number}: {' '.join(fields)!r} is not numbers") from None


def _lines(text: str):
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if line and not line.startswith("#"):
            yield number, line


def _read_wpl(text: str, commands: frozenset[int], kind: str) -> list[MissionItem]:
    items = []
    for number, line in list(_lines(text))[1:]:
        fields = line.split()
        if len(fields) != 12:
            raise FenceFileError(f"line {number}: a QGC WPL 110 line has 12 fields, got {len(fields)}")
        v = _floats(fields, number)
        command = int(v[3])
        if command not in commands:
            raise FenceFileError(f"line {number}: command {command} is not a {kind} item")
        x, y = _e7(v[8], "latitude", number), _e7(v[9], "longitude", number)
        items.append(MissionItem(len(items), int(v[2]), command, 0, int(v[11]), *v[4:8], x, y, v[10]))
    return items


def read_fence(text: str) -> list[MissionItem]:
    """Fence items of a MAVProxy point file or a QGC WPL 110 fence file."""
    lines = list(_lines(text))
    if lines and lines[0][1].startswith("QGC WPL"):
        if lines[0][1] != WPL_HEADER:
            raise FenceFileError(f"line {lines[0][0]}: only {WPL_HEADER!r} is read, got {lines[0][1]!r}")
        return _read_wpl(text, FENCE_COMMANDS, "fence")
    points = []
    for number, line in lines:
        fields = line.split()
        if len(fields) != 2:
            raise FenceFileError(f"line {number}: expected LAT LON, got {line!r}")
        lat, lon = _floats(fields, number)
        points.append((_e7(lat, "latitude", number), _e7(lon, "longitude", number)))
    if len(points) < 5:
        raise FenceFileError(
            f"{len(points)} points: a fence file has the return point, 3 or more vertices and the first "
            "vertex again"
        )
    if points[-1] != points[1]:
        raise FenceFileError("the last point must repeat the first vertex (it closes the polygon)")
    vertices = points[1:-1]
    items = [
        MissionItem(
            0, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 0, 0, 0, 0, 0, *points[0], 0.0
        )
    ]
    for x, y in vertices:
        items.append(
            MissionItem(
                len(items),
                mav.MAV_FRAME_GLOBAL,
                mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                0,
                0,
                float(len(vertices)),
                0,
                0,
                0,
                x,
                y,
                0.0,
            )  # fmt: skip
        )
    return items


def read_rally(text: str) -> list[MissionItem]:
    """Rally items of a MAVProxy ``RALLY`` file or a QGC WPL 110 rally file."""
    lines = list(_lines(text))
    if lines and lines[0][1].startswith("QGC WPL"):
        return _read_wpl(text, frozenset({mav.MAV_CMD_NAV_RALLY_POINT}), "rally")
    items = []
    for number, line in lines:
        fields = line.split()
        if len(fields) != 7 or fields[0].upper() != "RALLY":
            raise FenceFileError(f"line {number}: expected RALLY LAT LON ALT BREAK_ALT LAND_DIR FLAGS")
        lat, lon, alt = _floats(fields[1:4], number)
        items.append(
            MissionItem(
                len(items),
                mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                mav.MAV_CMD_NAV_RALLY_POINT,
                0,
                0,
                0,
                0,
                0,
                0,
                _e7(lat, "latitude", number),
                _e7(lon, "longitude", number),
                alt,
            )  # fmt: skip
        )
    return items


def write_wpl(items) -> str:
    """``items`` (MISSION_ITEM_INT-like) as QGC WPL 110, the format MAVProxy's fence/rally load reads."""
    lines = [WPL_HEADER]
    for seq, it in enumerate(items):
        fields = (seq, 0, it.frame, it.command, it.param1, it.param2, it.param3, it.param4)
        lines.append(
            "\t".join(f"{v:g}" if isinstance(v, float) else str(v) for v in fields)
            + f"\t{it.x * 1e-7:.7f}\t{it.y * 1e-7:.7f}\t{it.z:g}\t{it.autocontinue}"
        )
    return "\n".join(lines) + "\n"


def write_points(return_point: tuple[float, float], vertices) -> str:
    """A MAVProxy fence point file: the return point, the vertices (lat, lon deg), the first again."""
    rows = [return_point, *vertices, vertices[0]]
    return "".join(f"{lat:.7f} {lon:.7f}\n" for lat, lon in rows)
