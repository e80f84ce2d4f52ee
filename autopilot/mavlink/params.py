"""The PARAM_* protocol over :class:`autopilot.params.Params` (pure: messages in, messages out).

Integer parameters go on the wire as MAV_PARAM_TYPE_INT32; their float field is C-cast under the
ArduPilot identity and bytewise (the int's bits reinterpreted) under PX4, as MAVSDK decodes each.
"""

from __future__ import annotations

import struct

from autopilot.modes import Identity
from autopilot.params import ParamError, Params
from mavwire.dialect import mav

REAL32, INT32 = mav.MAV_PARAM_TYPE_REAL32, mav.MAV_PARAM_TYPE_INT32
#: the integer MAV_PARAM_TYPEs (PX4 sends each bytewise in the float field)
_INT_TYPES = frozenset(
    {
        mav.MAV_PARAM_TYPE_UINT8,
        mav.MAV_PARAM_TYPE_INT8,
        mav.MAV_PARAM_TYPE_UINT16,
        mav.MAV_PARAM_TYPE_INT16,
        mav.MAV_PARAM_TYPE_UINT32,
        mav.MAV_PARAM_TYPE_INT32,
    }
)


def _encode(value: float, is_int: bool, identity: Identity) -> tuple[float, int]:
    if not is_int:
        return value, REAL32
    if identity is Identity.PX4:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0], INT32
    return float(int(value)), INT32


def _decode(value: float, param_type: int, identity: Identity) -> float:
    if param_type in _INT_TYPES and identity is Identity.PX4:
        return float(struct.unpack("<i", struct.pack("<f", value))[0])
    return value


def _name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\x00", 1)[0]


class ParamProtocol:
    """``on_change(name)`` is called after a successful set; ``log(text)`` receives refusals."""

    def __init__(self, params: Params, identity: Identity, on_change, log) -> None:
        self.params = params
        self.identity = identity
        self._on_change = on_change
        self._log = log

    def value_msg(self, name: str):
        names = self.params.names()
        spec = self.params.spec(name)
        value, ptype = _encode(self.params[name], spec.is_int, self.identity)
        return mav.MAVLink_param_value_message(name.encode(), value, ptype, len(names), names.index(name))

    def handle(self, msg) -> list:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return [self.value_msg(n) for n in self.params.names()]
        if kind == "PARAM_REQUEST_READ":
            names = self.params.names()
            if msg.param_index >= 0:
                if msg.param_index < len(names):
                    return [self.value_msg(names[msg.param_index])]
                self._log(f"param index {msg.param_index} out of range (0..{len(names) - 1})")
                return []
            name = _name(msg.param_id)
            if name not in names:
                self._log(f"unknown parameter {name!r}")
                return []
            return [self.value_msg(name)]
        if kind == "PARAM_SET":
            name = _name(msg.param_id)
            try:
                self.params.set(name, _decode(msg.param_value, msg.param_type, self.identity))
            except ParamError as exc:
                self._log(str(exc))
                # answer with the value kept, so the GCS sees the set did not take
                return [self.value_msg(name)] if name in self.params.names() else []
            self._on_change(name)
            return [self.value_msg(name)]
        return []
