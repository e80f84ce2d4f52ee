"""Mission upload and download as pure state machines (no sockets, no clock reads).

Each transfer is driven by three calls from the I/O shell: :meth:`start` (first messages to send),
:meth:`on_message` (a message from the vehicle arrived) and :meth:`poll` (the time now, for
retries). Each returns the messages to send. Time is passed in (seconds, any monotonic origin).

Timeouts and retries follow what QGroundControl's PlanManager does on a lossy radio: every step has an
ack timeout (default 1.5 s), and on a timeout the last message is sent again, up to ``max_retries``
times in a row; any progress resets the count. The vehicle drives an upload by requesting items, so a
repeated request is answered again; a download re-requests the missing item.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.mavlink import mavlink


def mission_result_name(code: int) -> str:
    """MAV_MISSION_RESULT ``code`` as its enum name without the prefix (ACCEPTED, NO_SPACE, ...)."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    return entry.name.removeprefix("MAV_MISSION_") if entry is not None else str(code)


@dataclass(frozen=True)
class Target:
    """Who the transfer talks to (the vehicle) and who we are (for filtering replies)."""

    system: int
    component: int
    own_system: int = 255
    own_component: int = 190


class TransferFailed(RuntimeError):
    """A mission transfer that ended without success; the message says why."""


def item_message(item, seq: int, target: Target, mission_type: int):
    """A MISSION_ITEM_INT for ``item`` (any object with the MISSION_ITEM_INT field names) at ``seq``."""
    return mavlink.MAVLink_mission_item_int_message(
        target.system,
        target.component,
        seq,
        int(item.frame),
        int(item.command),
        int(item.current),
        int(item.autocontinue),
        float(item.param1),
        float(item.param2),
        float(item.param3),
        float(item.param4),
        int(item.x),
        int(item.y),
        float(item.z),
        mission_type,
    )


def _from_float_item(msg) -> mavlink.MAVLink_mission_item_int_message:
    """A legacy MISSION_ITEM (degrees as floats) as MISSION_ITEM_INT (degE7), for downloads."""
    positional = msg.frame not in (mavlink.MAV_FRAME_MISSION,)
    x = int(round(msg.x * 1e7)) if positional and math.isfinite(msg.x) else 0
    y = int(round(msg.y * 1e7)) if positional and math.isfinite(msg.y) else 0
    return mavlink.MAVLink_mission_item_int_message(
        msg.target_system,
        msg.target_component,
        msg.seq,
        msg.frame,
        msg.command,
        msg.current,
        msg.autocontinue,
        msg.param1,
        msg.param2,
        msg.param3,
        msg.param4,
        x,
        y,
        msg.z,
        getattr(msg, "mission_type", 0),
    )


class _Transfer:
    def __init__(self, target: Target, mission_type: int, timeout_s: float, max_retries: int):
        self.target = target
        self.mission_type = mission_type
        self.timeout_s = timeout_s
        self.max_retries = max_retries
        self.done = False
        self.error: str | None = None
        self._last: list = []
        self._deadline = math.inf
        self._retries = 0
        self.retries_total = 0

    def _from_vehicle(self, msg) -> bool:
        if msg.get_srcSystem() != self.target.system:
            return False
        if getattr(msg, "mission_type", 0) != self.mission_type:
            return False
        tsys = getattr(msg, "target_system", self.target.own_system)
        return tsys in (0, self.target.own_system)

    def _send(self, msgs: list, now: float) -> list:
        self._last = msgs
        self._deadline = now + self.timeout_s
        return msgs

    def _progress(self) -> None:
        self._retries = 0

    def _fail(self, reason: str) -> list:
        self.done = True
        self.error = reason
        self._deadline = math.inf
        return []

    def _succeed(self, final: list) -> list:
        self.done = True
        self._deadline = math.inf
        return final

    @property
    def deadline(self) -> float:
        """When :meth:`poll` next has something to do (inf when finished)."""
        return self._deadline

    def poll(self, now: float) -> list:
        if self.done or now < self._deadline:
            return []
        if self._retries >= self.max_retries:
            return self._fail(self._timeout_reason())
        self._retries += 1
        self.retries_total += 1
        return self._send(self._last, now)

    def _timeout_reason(self) -> str:
        return f"no answer from the vehicle after {self.max_retries} retries of {self.timeout_s:g} s"


class MissionUpload(_Transfer):
    """Upload ``items`` (objects with MISSION_ITEM_INT fields; their ``seq`` is replaced by position)."""

    def __init__(
        self, items: list, target: Target, mission_type: int = 0, timeout_s: float = 1.5, max_retries: int = 5
    ):
        super().__init__(target, mission_type, timeout_s, max_retries)
        self.items = list(items)
        self.requested: set[int] = set()
        self.result: int | None = None

    def start(self, now: float) -> list:
        count = mavlink.MAVLink_mission_count_message(
            self.target.system, self.target.component, len(self.items), self.mission_type
        )
        return self._send([count], now)

    def on_message(self, msg, now: float) -> list:
        if self.done or not self._from_vehicle(msg):
            return []
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            seq = msg.seq
            if not 0 <= seq < len(self.items):
                return self._fail(f"vehicle requested item {seq} of a {len(self.items)}-item mission")
            if seq not in self.requested:
                self.requested.add(seq)
                self._progress()
            return self._send([item_message(self.items[seq], seq, self.target, self.mission_type)], now)
        if kind == "MISSION_ACK":
            self.result = msg.type
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                name = mission_result_name(msg.type)
                return self._fail(f"vehicle rejected the mission: {name}")
            if len(self.requested) < len(self.items):
                return self._fail(
                    f"vehicle accepted after only {len(self.requested)} of {len(self.items)} items"
                )
            return self._succeed([])
        return []


class MissionDownload(_Transfer):
    """Download the vehicle's list; :attr:`items` holds MISSION_ITEM_INT messages when done."""

    def __init__(self, target: Target, mission_type: int = 0, timeout_s: float = 1.5, max_retries: int = 5):
        super().__init__(target, mission_type, timeout_s, max_retries)
        self.count: int | None = None
        self.items: list = []

    def start(self, now: float) -> list:
        req = mavlink.MAVLink_mission_request_list_message(
            self.target.system, self.target.component, self.mission_type
        )
        return self._send([req], now)

    def _request(self, seq: int, now: float) -> list:
        req = mavlink.MAVLink_mission_request_int_message(
            self.target.system, self.target.component, seq, self.mission_type
        )
        return self._send([req], now)

    def _ack(self) -> list:
        return [
            mavlink.MAVLink_mission_ack_message(
                self.target.system, self.target.component, mavlink.MAV_MISSION_ACCEPTED, self.mission_type
            )
        ]

    def on_message(self, msg, now: float) -> list:
        if self.done or not self._from_vehicle(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self.count is None:
            self.count = msg.count
            self._progress()
            if self.count == 0:
                return self._succeed(self._ack())
            return self._request(0, now)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and self.count is not None:
            if msg.seq != len(self.items):
                return []  # a late duplicate; the request for the item we want is still out
            self.items.append(msg if kind == "MISSION_ITEM_INT" else _from_float_item(msg))
            self._progress()
            if len(self.items) == self.count:
                return self._succeed(self._ack())
            return self._request(len(self.items), now)
        if kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            return self._fail(f"vehicle refused the download: {mission_result_name(msg.type)}")
        return []
