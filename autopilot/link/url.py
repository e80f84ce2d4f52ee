"""Link URLs: ``udpout:HOST:PORT``, ``udpin:HOST:PORT``, ``tcpin:HOST:PORT``, ``tcp:HOST:PORT``
(client), ``serial:DEVICE:BAUD``. Pure parsing with one-line errors naming the bad value."""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ("udpout", "udpin", "tcpin", "tcp", "serial")


@dataclass(frozen=True, slots=True)
class LinkUrl:
    kind: str
    host: str  # the device path for serial
    port: int  # the baud rate for serial

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_url(text: str, allowed: tuple[str, ...] = KINDS) -> LinkUrl:
    """Parse ``text``; raises ValueError naming it if it is not a link URL of an ``allowed`` kind."""
    kind, sep, rest = text.partition(":")
    if not sep or kind not in allowed:
        forms = ", ".join(k + (":DEV:BAUD" if k == "serial" else ":HOST:PORT") for k in allowed)
        raise ValueError(f"link {text!r}: expected one of {forms}")
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host:
        raise ValueError(f"link {text!r}: missing host/device or port/baud")
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"link {text!r}: port/baud {port_text!r} is not an integer") from None
    limit = 4_000_000 if kind == "serial" else 65535
    if not (0 <= port <= limit) or (kind in ("udpout", "tcp", "serial") and port == 0):
        raise ValueError(f"link {text!r}: port/baud {port} out of range")
    return LinkUrl(kind, host, port)
