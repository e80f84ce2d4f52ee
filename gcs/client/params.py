"""Parameter values and the list download (pure).

PARAM_VALUE carries every value in a float field. Integer parameters are encoded two ways
(MAVLink's MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST and _BYTEWISE): ArduPilot casts (the float's
value is the integer), PX4 copies the bytes (the float's bits are the integer). :func:`decode` and
:func:`encode` undo and apply that.
"""

from __future__ import annotations

import math
import struct

from gcs.mavlink import mavlink
from mavwire.retransmit import RetransmitTimer

INT_TYPES = {
    mavlink.MAV_PARAM_TYPE_UINT8,
    mavlink.MAV_PARAM_TYPE_INT8,
    mavlink.MAV_PARAM_TYPE_UINT16,
    mavlink.MAV_PARAM_TYPE_INT16,
    mavlink.MAV_PARAM_TYPE_UINT32,
    mavlink.MAV_PARAM_TYPE_INT32,
}


def param_id(raw) -> str:
    """The parameter name from PARAM_VALUE.param_id (bytes or str, NUL padded to 16)."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return raw.split("\x00", 1)[0]


def decode(value: float, param_type: int, autopilot: int) -> float | int:
    """The parameter's value: an int for integer types, else the float."""
    if param_type not in INT_TYPES:
        return float(value)
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return struct.unpack("<i", struct.pack("<f", value))[0]
    return int(round(value))


def encode(value: float | int, param_type: int, autopilot: int) -> float:
    """The float to put in PARAM_SET.param_value for ``value`` of ``param_type``."""
    if param_type not in INT_TYPES:
        return float(value)
    if isinstance(value, float) and not value.is_integer():
        raise ValueError(f"parameter value {value!r} is not an integer")
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(int(value))


def values_equal(a: float, b: float) -> bool:
    """Whether a PARAM_VALUE echo confirms a PARAM_SET (float32 rounding allowed)."""
    return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9)


class ParamListCollector:
    """Collects a PARAM_REQUEST_LIST answer; knows which indices are still missing.

    Like QGroundControl, the shell waits for the stream to go quiet, then asks for each missing index
    with PARAM_REQUEST_READ.
    """

    def __init__(self, autopilot: int):
        self.autopilot = autopilot
        self.count: int | None = None
        self.by_index: dict[int, tuple[str, float | int, int]] = {}

    def add(self, msg) -> bool:
        """Record one PARAM_VALUE; returns True when it was new."""
        self.count = msg.param_count
        if msg.param_index in self.by_index or msg.param_index >= msg.param_count:
            return False
        name = param_id(msg.param_id)
        self.by_index[msg.param_index] = (
            name,
            decode(msg.param_value, msg.param_type, self.autopilot),
            msg.param_type,
        )
        return True

    def missing(self) -> list[int]:
        if self.count is None:
            return []
        return [i for i in range(self.count) if i not in self.by_index]

    @property
    def complete(self) -> bool:
        return self.count is not None and not self.missing()

    def values(self) -> dict[str, float | int]:
        return {name: value for name, value, _ in (self.by_index[i] for i in sorted(self.by_index))}

    def types(self) -> dict[str, int]:
        return {name: ptype for name, _, ptype in self.by_index.values()}


class ParamRequest:
    """One PARAM_REQUEST_READ or PARAM_SET until its PARAM_VALUE comes (pure: time passed in, s).

    The request is sent again whenever the retransmit timer runs out, until ``timeout_s`` after
    :meth:`start`. With ``expect`` (the wire value of a PARAM_SET) only an echo equal to it ends the
    exchange early: a PARAM_VALUE with another value may be a late answer to an earlier read, so
    "refused" is concluded only when the timeout ends with other values and no match.
    """

    def __init__(
        self, name: str, request, timer: RetransmitTimer, timeout_s: float, expect: float | None = None
    ):
        self.name, self.request, self.timer = name, request, timer
        self.timeout_s, self.expect = timeout_s, expect
        self.answer = None
        self.other = None  # the last PARAM_VALUE of this name that did not match ``expect``
        self.done = False
        self._end = self._next = math.inf
        self._sent_at: float | None = None
        self._attempt = 0

    @property
    def deadline(self) -> float:
        return math.inf if self.done else min(self._next, self._end)

    def start(self, now: float) -> list:
        self._end = now + self.timeout_s
        self._sent_at = now
        self._next = now + self.timer.backed_off(0)
        return [self.request]

    def on_message(self, msg, now: float) -> list:
        if self.done or msg.get_type() != "PARAM_VALUE" or param_id(msg.param_id) != self.name:
            return []
        if self.expect is not None and not values_equal(msg.param_value, self.expect):
            self.other = msg
            return []
        if self._sent_at is not None:
            self.timer.sample(now - self._sent_at)
        self.answer, self.done = msg, True
        return []

    def poll(self, now: float) -> list:
        if self.done:
            return []
        if now >= self._end:
            self.done = True
            return []
        if now < self._next:
            return []
        self._sent_at = None  # Karn: an answer to a re-sent request is not a sample
        self._attempt += 1
        self._next = now + self.timer.backed_off(self._attempt)
        return [self.request]
