"""Mission files: QGC ``.plan`` (JSON), QGC WPL 110 ``.waypoints`` and a GeoJSON of a survey.

Readers return a :class:`MissionFile` whose ``items`` are the mission proper, seq 0 first, without the
home line a ``.waypoints`` file starts with (that goes to ``home``); upload them as they are. Files
hold degrees (lat, lon) and metres (altitude); items hold MISSION_ITEM_INT's integers (deg * 1e7).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from gcs.planning import items as it
from gcs.planning.errors import PlanningError, read_input
from mavwire.dialect import mav
from mavwire.mission import POSITIONAL

WPL_HEADER = "QGC WPL 110"
PLAN_VERSION = 1
MISSION_VERSION = 2


@dataclass
class MissionFile:
    """A mission read from a file.

    items: the mission, seq 0..n-1. home: (lat_deg, lon_deg, alt_m AMSL) or None.
    polygons: survey polygons of a .plan, each a list of (lat_deg, lon_deg).
    """

    items: list[it.MissionItem]
    home: tuple[float, float, float] | None = None
    polygons: list[list[tuple[float, float]]] | None = None


def _deg(e7: int) -> str:
    """Exact decimal degrees of a 1e7-scaled integer (no float rounding on the way to text)."""
    sign = "-" if e7 < 0 else ""
    whole, frac = divmod(abs(e7), 10_000_000)
    return f"{sign}{whole}.{frac:07d}"


def _num(value: float) -> str:
    return "nan" if math.isnan(value) else repr(float(value))


# ---------------------------------------------------------------- .waypoints (QGC WPL 110)


def waypoints_text(mission: list[it.MissionItem], home: tuple[float, float, float]) -> str:
    """QGC WPL 110 text: line 0 is home (frame 0, AMSL, current 1), then the mission from seq 1
    (a DO_JUMP's target in the file's numbering)."""
    lines = [
        WPL_HEADER,
        "\t".join(
            [
                "0",
                "1",
                str(mav.MAV_FRAME_GLOBAL),
                str(mav.MAV_CMD_NAV_WAYPOINT),
                "0",
                "0",
                "0",
                "0",
                _deg(it.deg_to_e7(home[0])),
                _deg(it.deg_to_e7(home[1])),
                _num(home[2]),
                "1",
            ]
        ),
    ]
    for item in (it.jump_target_out(m, 1) for m in mission):
        lines.append(
            "\t".join(
                [
                    str(item.seq + 1),
                    "0",
                    str(item.frame),
                    str(item.command),
                    _num(item.param1),
                    _num(item.param2),
                    _num(item.param3),
                    _num(item.param4),
                    _deg(item.x),
                    _deg(item.y),
                    _num(item.z),
                    str(item.autocontinue),
                ]
            )
        )
    return "\n".join(lines) + "\n"


def home_item(home: tuple[float, float, float]) -> it.MissionItem:
    """The home line at seq 0 (``home``: lat, lon deg, alt m AMSL): a frame-0 NAV_WAYPOINT, current."""
    return it.MissionItem(
        0, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT, 1, 1, 0.0, 0.0, 0.0, 0.0,
        it.deg_to_e7(home[0]), it.deg_to_e7(home[1]), float(home[2]),
    )  # fmt: skip


def for_autopilot(
    mission: list[it.MissionItem], home: tuple[float, float, float], autopilot: int
) -> list[it.MissionItem]:
    """The list to upload for ``mission`` (seq 0..n-1) to a vehicle whose HEARTBEAT says ``autopilot``
    (MAV_AUTOPILOT). ArduPilot's seq 0 is home and never flown, so under ArduPilot the home line goes
    first and the mission follows from seq 1 (DO_JUMP targets with it), as MAVProxy's ``wp load`` and
    MAVSDK's QGC import do; any other autopilot flies seq 0, so it gets the mission as it is."""
    if autopilot != mav.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return list(mission)
    return it.renumber([replace(home_item(home), seq=-1), *mission])


def mission_proper(items: list[it.MissionItem], autopilot: int) -> list[it.MissionItem]:
    """The mission in a list downloaded from ``autopilot``: under ArduPilot without seq 0 (home),
    renumbered from 0 (:func:`for_autopilot` undone). ValueError if a DO_JUMP targets home."""
    if autopilot != mav.MAV_AUTOPILOT_ARDUPILOTMEGA or not items:
        return list(items)
    return it.renumber(items[1:])


def _e7(text: str, what: str, line_no: int, path) -> int:
    """A latitude/longitude column (deg) as degrees * 1e7; PlanningError unless a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise PlanningError(f"{path}: line {line_no}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise PlanningError(f"{path}: line {line_no}: {what} {text!r} is not a finite number")
    return it.deg_to_e7(value)


#: MISSION_ITEM_INT's integer fields and their wire ranges (seq is renumbered, so not checked here)
_WIRE_INTS = {
    "frame": (0, 0xFF),
    "command": (0, 0xFFFF),
    "current": (0, 0xFF),
    "autocontinue": (0, 0xFF),
    "x": (-(2**31), 2**31 - 1),
    "y": (-(2**31), 2**31 - 1),
}
_FLOAT32_MAX = 3.4028234663852886e38


def _wire_problem(item: it.MissionItem) -> str:
    """'' if ``item`` packs as a MISSION_ITEM_INT, else which field does not fit (x, y in deg * 1e7)."""
    for name, (low, high) in _WIRE_INTS.items():
        value = getattr(item, name)
        if not low <= value <= high:
            return f"{name} {value} is outside MISSION_ITEM_INT's [{low}, {high}]"
    for name in ("param1", "param2", "param3", "param4", "z"):
        value = getattr(item, name)
        if math.isfinite(value) and abs(value) > _FLOAT32_MAX:
            return f"{name} {value!r} is beyond a float32"
    return ""


def read_waypoints(path: str | Path) -> MissionFile:
    """Read a QGC WPL 110 file; a frame-0 waypoint at seq 0 is taken as home."""
    path = Path(path)
    lines = read_input(path, "mission file").splitlines()
    if lines:
        lines[0] = lines[0].lstrip("\ufeff")
    if not lines or lines[0].strip() != WPL_HEADER:
        first = lines[0].strip() if lines else ""
        raise PlanningError(f"{path}: first line {first!r} is not {WPL_HEADER!r}")
    rows = []
    for no, line in enumerate(lines[1:], start=2):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        f = line.split()
        if len(f) != 12:
            raise PlanningError(f"{path}: line {no} has {len(f)} fields, not 12")
        try:
            seq, current, frame, command = (int(v) for v in f[:4])
            params = [float(v) for v in f[4:8]]
            z, auto = float(f[10]), int(f[11])
        except ValueError as exc:
            raise PlanningError(f"{path}: line {no}: {exc}") from None
        if seq == 0 and command == 0:
            command = mav.MAV_CMD_NAV_WAYPOINT
        row = it.MissionItem(
            seq,
            frame,
            command,
            current,
            auto,
            *params,
            _e7(f[8], "latitude", no, path),
            _e7(f[9], "longitude", no, path),
            z,
        )
        problem = _wire_problem(row)
        if problem:
            raise PlanningError(f"{path}: line {no}: {problem}")
        rows.append(row)
    home = None
    if (
        rows
        and rows[0].seq == 0
        and rows[0].frame == mav.MAV_FRAME_GLOBAL
        and rows[0].command == mav.MAV_CMD_NAV_WAYPOINT
    ):
        first = rows.pop(0)
        home = (first.lat_deg, first.lon_deg, first.z)
    try:
        return MissionFile(it.renumber(rows), home)
    except ValueError as exc:
        raise PlanningError(f"{path}: {exc}") from None


# ---------------------------------------------------------------- .plan (QGC JSON)


def _params(item: it.MissionItem) -> list:
    vals = [item.param1, item.param2, item.param3, item.param4]
    vals += [item.x * 1e-7, item.y * 1e-7] if item.command in POSITIONAL else [0, 0]
    vals.append(item.z)
    return [None if isinstance(v, float) and math.isnan(v) else v for v in vals]


def simple_item(item: it.MissionItem) -> dict:
    """A QGC SimpleItem; doJumpId is seq + 1 as QGC numbers them (a DO_JUMP's target is a doJumpId)."""
    item = it.jump_target_out(item, 1)
    return {
        "type": "SimpleItem",
        "autoContinue": bool(item.autocontinue),
        "command": item.command,
        "doJumpId": item.seq + 1,
        "frame": item.frame,
        "params": _params(item),
    }


def plan_document(
    mission: list[it.MissionItem],
    home: tuple[float, float, float],
    cruise_speed_mps: float,
    survey: dict | None = None,
) -> dict:
    """A QGC plan (file version 1, mission version 2).

    survey: optional {"first": seq, "last": seq, ...ComplexItem keys}: items first..last go inside a
    survey ComplexItem (TransectStyleComplexItem.Items), which QGroundControl replays as stored.
    """
    out = []
    i = 0
    while i < len(mission):
        if survey is not None and mission[i].seq == survey["first"]:
            inner = [simple_item(x) for x in mission[i : survey["last"] + 1]]
            complex_item = {k: v for k, v in survey.items() if k not in ("first", "last", "transect")}
            complex_item["TransectStyleComplexItem"] = dict(survey["transect"], Items=inner)
            out.append(complex_item)
            i = survey["last"] + 1
            continue
        out.append(simple_item(mission[i]))
        i += 1
    return {
        "fileType": "Plan",
        "version": PLAN_VERSION,
        "groundStation": "cropwing",
        "mission": {
            "version": MISSION_VERSION,
            "firmwareType": mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
            "vehicleType": mav.MAV_TYPE_FIXED_WING,
            "cruiseSpeed": cruise_speed_mps,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": list(home),
            "items": out,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    }


def _item_from_json(d: dict, index: int, path) -> it.MissionItem:
    """The item with seq = its doJumpId (QGC's own numbering, default index + 1), so that
    renumbering maps DO_JUMP targets."""
    item = _simple_item_from_json(d, index, path)
    problem = _wire_problem(item)
    if problem:
        raise PlanningError(f"{path}: mission item {index}: {problem}")
    return item


def _simple_item_from_json(d, index: int, path) -> it.MissionItem:
    seq = index
    if not isinstance(d, dict):
        raise PlanningError(f"{path}: mission item {index}: bad SimpleItem ({d!r} is not an object)")
    try:
        seq = int(d.get("doJumpId", index + 1))
        p = [math.nan if v is None else float(v) for v in d["params"]]
        if len(p) != 7:
            raise ValueError(f"params has {len(p)} values, not 7")
        return it.MissionItem(
            seq,
            int(d["frame"]),
            int(d["command"]),
            0,
            int(bool(d.get("autoContinue", True))),
            p[0],
            p[1],
            p[2],
            p[3],
            it.deg_to_e7(p[4]) if math.isfinite(p[4]) else 0,
            it.deg_to_e7(p[5]) if math.isfinite(p[5]) else 0,
            p[6],
        )
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise PlanningError(f"{path}: mission item {index}: bad SimpleItem ({exc})") from None


def read_plan(path: str | Path) -> MissionFile:
    """Read a QGC .plan: SimpleItems and the stored Items of complex items, in order."""
    path = Path(path)
    try:
        data = json.loads(read_input(path, "mission file"))
    except json.JSONDecodeError as exc:
        raise PlanningError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise PlanningError(f"{path}: fileType is not 'Plan'")
    if data.get("version") != PLAN_VERSION:
        raise PlanningError(f"{path}: plan version {data.get('version')!r} is not {PLAN_VERSION}")
    mission = data.get("mission") or {}
    if not isinstance(mission, dict) or mission.get("version") != MISSION_VERSION:
        version = mission.get("version") if isinstance(mission, dict) else mission
        raise PlanningError(f"{path}: mission version {version!r} is not {MISSION_VERSION}")
    entries = mission.get("items", [])
    if not isinstance(entries, list):
        raise PlanningError(f"{path}: mission items is not a list")
    flat, polygons = [], []
    for index, entry in enumerate(entries):
        kind = entry.get("type") if isinstance(entry, dict) else None
        if kind == "SimpleItem":
            flat.append(entry)
        elif kind == "ComplexItem":
            transect = entry.get("TransectStyleComplexItem")
            stored = transect.get("Items") if isinstance(transect, dict) else None
            if not isinstance(stored, list):
                raise PlanningError(
                    f"{path}: complex item {entry.get('complexItemType')!r} has no stored Items"
                )
            flat += stored
            if entry.get("polygon"):
                polygons.append(_polygon(entry["polygon"], index, path))
        else:
            raise PlanningError(f"{path}: mission item {index}: unknown mission item type {kind!r}")
    try:
        items_ = it.renumber([_item_from_json(d, i, path) for i, d in enumerate(flat)])
    except ValueError as exc:
        raise PlanningError(f"{path}: {exc}") from None
    return MissionFile(items_, _home(mission.get("plannedHomePosition"), path), polygons or None)


def _polygon(points, index: int, path) -> list[tuple[float, float]]:
    """A ComplexItem's polygon: [[lat, lon], ...] of finite numbers."""
    try:
        out = [(float(a), float(b)) for a, b in points]
    except (TypeError, ValueError) as exc:
        raise PlanningError(
            f"{path}: mission item {index}: polygon is not [[lat, lon], ...] ({exc})"
        ) from None
    if not all(math.isfinite(a) and math.isfinite(b) for a, b in out):
        raise PlanningError(f"{path}: mission item {index}: polygon has a non-finite vertex")
    return out


def _home(home, path) -> tuple[float, float, float] | None:
    """plannedHomePosition: [lat, lon, alt_amsl] of finite numbers, or absent."""
    if not home:
        return None
    try:
        lat, lon, alt = (float(v) for v in home)
    except (TypeError, ValueError):
        raise PlanningError(f"{path}: plannedHomePosition {home!r} is not [lat, lon, alt_amsl]") from None
    if not all(math.isfinite(v) for v in (lat, lon, alt)):
        raise PlanningError(f"{path}: plannedHomePosition {home!r} is not finite")
    return lat, lon, alt


def is_waypoints_file(path: str | Path) -> bool:
    """Whether a file starts with the ``QGC WPL 110`` header (ArduPilot keeps these in ``.txt`` files)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(WPL_HEADER) + 8)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].strip() == WPL_HEADER.encode()


def read_mission(path: str | Path) -> MissionFile:
    """Read a ``.plan``, or a QGC WPL 110 file (``.waypoints``, or any file with that header)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".plan":
        return read_plan(path)
    if suffix in (".waypoints", ".mission") or is_waypoints_file(path):
        return read_waypoints(path)
    if suffix == ".txt":
        raise PlanningError(f"mission file {str(path)!r} does not start with {WPL_HEADER!r}")
    raise PlanningError(f"mission file {str(path)!r}: unknown format {suffix!r} (use .plan or .waypoints)")


# ---------------------------------------------------------------- writing


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(files: dict[Path, str]) -> None:
    """Write several text files all or nothing: each goes to a temporary file first, then renamed."""
    temps: list[tuple[str, Path]] = []
    try:
        for target, text in files.items():
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
            temps.append((tmp, target))
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.chmod(tmp, 0o666 & ~_umask())
        for tmp, target in temps:
            os.replace(tmp, target)
    finally:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
