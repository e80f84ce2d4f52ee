"""Connection URLs -> pymavlink device strings (pure), on :func:`mavwire.links.parse_link`.

Accepted forms, the MAVSDK style and the MAVProxy/pymavlink style alike:

- ``udpin://0.0.0.0:14550`` or ``udpin:0.0.0.0:14550``: listen (the vehicle pushes to us);
- ``udpout://127.0.0.1:14580`` or ``udpout:127.0.0.1:14580``: send to a listening vehicle;
- ``tcp://host:port`` / ``tcpout:host:port`` (connect), ``tcpin://0.0.0.0:port`` (listen);
- ``serial:///dev/ttyUSB0:57600`` or ``serial:/dev/ttyUSB0:57600``.
"""

from __future__ import annotations

from dataclasses import dataclass

from mavwire.links import BadLink, parse_link

#: baud pymavlink assumes when a link is not serial (it ignores it then)
DEFAULT_BAUD = 115200


class BadUrl(BadLink):
    """A connection URL that cannot be understood; the message names it."""


@dataclass(frozen=True)
class Device:
    """A pymavlink device string and, for serial links, the baud rate."""

    device: str
    baud: int = DEFAULT_BAUD


def parse_url(url: str) -> Device:
    """Translate ``url`` into the device string `mavutil.mavlink_connection` expects; BadUrl if not."""
    try:
        link = parse_link(url)
    except BadLink as exc:
        raise BadUrl(str(exc)) from None
    return Device(link.pymavlink_device, link.port if link.kind == "serial" else DEFAULT_BAUD)
