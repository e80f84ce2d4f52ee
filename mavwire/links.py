"""Link connection strings, as every cropwing process and the MAVProxy/MAVSDK world write them.

``udpout:HOST:PORT`` (send to a listener), ``udpin:HOST:PORT`` (listen), ``tcpin:HOST:PORT`` (listen),
``tcp:HOST:PORT`` (connect), ``serial:DEVICE:BAUD``. MAVSDK's ``scheme://`` spelling and the aliases
``udp`` (= udpin) and ``tcpout`` (= tcp) are read too. Pure parsing; every error is one line naming
the bad text.
"""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ("udpout", "udpin", "tcpin", "tcp", "serial")
_ALIASES = {"udp": "udpin", "tcpout": "tcp"}
_PORT_REQUIRED = ("udpout", "tcp", "serial")  # port 0 ("any free port") only where we listen
MAX_BAUD = 4_000_000


class BadLink(ValueError):
    """A connection string that cannot be understood; the message names it and the forms expected."""


@dataclass(frozen=True, slots=True)
class LinkUrl:
    """A parsed link. ``host`` is the device path for serial, ``port`` the baud rate."""

    kind: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"

    @property
    def pymavlink_device(self) -> str:
        """The device string ``pymavlink.mavutil.mavlink_connection`` takes (serial: the path; pass
        ``baud=self.port`` beside it)."""
        return self.host if self.kind == "serial" else str(self)


def _forms(allowed: tuple[str, ...]) -> str:
    return ", ".join(k + (":DEV:BAUD" if k == "serial" else ":HOST:PORT") for k in allowed)


def parse_link(text: str, allowed: tuple[str, ...] = KINDS) -> LinkUrl:
    """Parse ``text`` into a :class:`LinkUrl` of one of the ``allowed`` kinds; :class:`BadLink` if not.

    An empty host means this machine (127.0.0.1), for a listening kind too: a link listens on every
    interface (0.0.0.0) only when told so.
    """
    scheme, sep, rest = text.partition(":")
    kind = _ALIASES.get(scheme.lower(), scheme.lower())
    if not sep or kind not in allowed:
        raise BadLink(f"link {text!r}: expected one of {_forms(allowed)}")
    rest = rest.removeprefix("//")
    host, sep, port_text = rest.rpartition(":")
    if not sep or (kind == "serial" and not host):
        raise BadLink(f"link {text!r}: missing host/device or port/baud")
    try:
        port = int(port_text)
    except ValueError:
        raise BadLink(f"link {text!r}: port/baud {port_text!r} is not an integer") from None
    limit = MAX_BAUD if kind == "serial" else 65535
    if not 0 <= port <= limit or (kind in _PORT_REQUIRED and port == 0):
        raise BadLink(f"link {text!r}: port/baud {port} out of range")
    if not host:
        host = "127.0.0.1"
    return LinkUrl(kind, host, port)
