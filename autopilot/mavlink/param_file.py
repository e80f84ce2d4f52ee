"""The packed parameter file ``@PARAM/param.pck`` that MAVProxy and QGroundControl fetch over MAVFTP.

Layout (little-endian), as ArduPilot serves it: a header ``u16 magic, u16 num_params, u16
total_params`` (magic 0x671B, 0x671C when defaults follow), then per parameter one type byte (low
nibble 3 int32 / 4 float; high nibble bit 0: a default follows), one byte of name compression (low
nibble: characters shared with the previous name; high nibble: suffix length - 1), the name suffix,
the value and, only when it differs, the default. No padding: the file is served from a snapshot, so
no read can see a value half written.

Pure: parameters in, bytes out.
"""

from __future__ import annotations

import struct

from autopilot.params import Params

MAGIC, MAGIC_WITH_DEFAULTS = 0x671B, 0x671C
INT32, FLOAT = 3, 4
_FORMAT = {INT32: "<i", FLOAT: "<f"}
MAX_NAME = 16


class QueryError(ValueError):
    """A query the file cannot answer (the message names the key)."""


def parse_query(query: str) -> tuple[int, int | None, bool]:
    """(start, count or None for all, with defaults) from ``start=N&count=N&withdefaults=1``."""
    start, count, defaults = 0, None, False
    for part in filter(None, query.split("&")):
        key, _, value = part.partition("=")
        if key not in ("start", "count", "withdefaults") or not value.isdigit():
            raise QueryError(f"param.pck: bad query {part!r}")
        if key == "start":
            start = int(value)
        elif key == "count":
            count = int(value)
        else:
            defaults = value != "0"
    return start, count, defaults


def _shared_prefix(a: bytes, b: bytes) -> int:
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y or n == 15:
            break
        n += 1
    return n


def encode(params: Params, start: int = 0, count: int | None = None, with_defaults: bool = False) -> bytes:
    """The file of parameters ``start`` .. ``start + count`` (in PARAM_VALUE index order)."""
    names = params.names()
    chosen = names[start : None if count is None else start + count]
    out = bytearray(
        struct.pack("<HHH", MAGIC_WITH_DEFAULTS if with_defaults else MAGIC, len(chosen), len(names))
    )
    previous = b""
    for name in chosen:
        raw = name.encode("ascii")[:MAX_NAME]
        spec = params.spec(name)
        kind = INT32 if spec.is_int else FLOAT
        value, default = params[name], spec.default
        has_default = with_defaults and value != default
        shared = _shared_prefix(previous, raw)
        suffix = raw[shared:]
        if not suffix:  # a name equal to the previous one still carries one character
            shared -= 1
            suffix = raw[shared:]
        out.append(kind | (0x10 if has_default else 0))
        out.append(shared | ((len(suffix) - 1) << 4))
        out += suffix
        fmt = _FORMAT[kind]
        cast = int if kind == INT32 else float
        out += struct.pack(fmt, cast(value))
        if has_default:
            out += struct.pack(fmt, cast(default))
        previous = raw
    return bytes(out)
