"""Connection URLs -> pymavlink device strings (pure).

Accepted forms, the MAVSDK style and the MAVProxy/pymavlink style alike:

- ``udpin://0.0.0.0:14550`` or ``udpin:0.0.0.0:14550``: listen (the vehicle pushes to us);
- ``udpout://127.0.0.1:14580`` or ``udpout:127.0.0.1:14580``: send to a listening vehicle;
- ``tcp://host:port`` / ``tcpout:host:port`` (connect), ``tcpin://0.0.0.0:port`` (listen);
- ``serial:///dev/ttyUSB0:57600`` or ``serial:/dev/ttyUSB0:57600``.
"""

from __future__ import annotations

from dataclasses import dataclass


class BadUrl(ValueError):
    """A connection URL that cannot be understood; the message names it."""


@dataclass(frozen=True)
class Device:
    """A pymavlink device string and, for serial links, the baud rate."""

    device: str
    baud: int = 115200


_SCHEMES = {
    "udpin": "udpin",
    "udpout": "udpout",
    "udp": "udpin",
    "tcp": "tcp",
    "tcpout": "tcp",
    "tcpin": "tcpin",
    "serial": "serial",
}


def parse_url(url: str) -> Device:
    """Translate ``url`` into the device string `mavutil.mavlink_connection` expects."""
    if ":" not in url:
        raise BadUrl(f"bad connection URL {url!r}: expected SCHEME:HOST:PORT, e.g. udpin:0.0.0.0:14550")
    scheme, rest = url.split(":", 1)
    scheme = scheme.lower()
    if scheme not in _SCHEMES:
        raise BadUrl(
            f"bad connection URL {url!r}: unknown scheme {scheme!r} "
            f"(use one of {', '.join(sorted(_SCHEMES))})"
        )
    rest = rest[2:] if rest.startswith("//") else rest
    if scheme == "serial":
        path, sep, baud = rest.rpartition(":")
        if not sep or not path or not baud.isdigit():
            raise BadUrl(f"bad connection URL {url!r}: expected serial:DEVICE:BAUD")
        return Device(path, int(baud))
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise BadUrl(f"bad connection URL {url!r}: expected {scheme}:HOST:PORT with a port 0..65535")
    if not host:
        host = "0.0.0.0" if _SCHEMES[scheme] in ("udpin", "tcpin") else "127.0.0.1"
    return Device(f"{_SCHEMES[scheme]}:{host}:{int(port)}")
