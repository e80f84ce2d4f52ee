"""Byte transports for GCS links: each knows its peers and replies to whoever sent.

``recv()`` returns [(peer, bytes)]; ``send(peer, data)`` answers one peer; ``broadcast(data)`` goes
to every live peer. Non-blocking sockets, driven by the event loop's selector.
"""

from __future__ import annotations

import os
import socket
import termios

PEER_SILENT_S = 10.0  # a udpin peer silent this long stops getting telemetry (as MAVSDK drops senders)


class _Udp:
    """A non-blocking UDP socket: drains every datagram waiting, sends fire-and-forget."""

    datagrams = True

    def __init__(self, bind: tuple[str, int]) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.sock.setblocking(False)

    def fileno(self) -> int:
        return self.sock.fileno()

    def heard(self, peer, wall_s: float) -> None:
        """``peer`` sent a valid (and, with a key, signed) frame at ``wall_s``."""

    def recv(self, wall_s: float) -> list[tuple[object, bytes]]:
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except OSError:  # nothing waiting, or ICMP port unreachable from a peer not listening yet
                return out
            out.append((addr, data))

    def send(self, peer, data: bytes) -> None:
        try:
            self.sock.sendto(data, peer)
        except OSError:
            pass  # nobody listening yet: UDP telemetry is fire-and-forget

    def close(self) -> None:
        self.sock.close()


class UdpOut(_Udp):
    """Pushes to one fixed address (PX4 SITL style) and hears only that address: the socket is
    connected to it, so the kernel binds the interface that reaches it and drops datagrams from
    anyone else (no other socket can redirect the telemetry)."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__(("0.0.0.0", 0))
        self.peer = (socket.gethostbyname(host), port)
        self.sock.connect(self.peer)

    def send(self, peer, data: bytes) -> None:
        try:
            self.sock.send(data)  # replies too go to the configured address only
        except OSError:
            pass

    def broadcast(self, data: bytes, wall_s: float) -> None:
        self.send(self.peer, data)


class UdpIn(_Udp):
    """Listens; every address that sent a valid frame within PEER_SILENT_S is a peer."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__((host, port))
        self.peers: dict[tuple[str, int], float] = {}

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def heard(self, peer, wall_s: float) -> None:
        self.peers[peer] = wall_s

    def broadcast(self, data: bytes, wall_s: float) -> None:
        for addr, heard in list(self.peers.items()):
            if wall_s - heard > PEER_SILENT_S:
                del self.peers[addr]
            else:
                self.send(addr, data)


class TcpIn:
    """Listens for TCP clients; each connection is a peer. ``accept`` is the listener's handler."""

    def __init__(self, host: str, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.listen(4)
        self.sock.setblocking(False)
        self.conns: list[socket.socket] = []

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def fileno(self) -> int:
        return self.sock.fileno()

    def sockets(self) -> list[socket.socket]:
        return [self.sock, *self.conns]

    def heard(self, peer, wall_s: float) -> None:
        """A connection is a peer from its accept on (TCP has no spoofed sources)."""

    def recv(self, wall_s: float) -> list[tuple[object, bytes]]:
        out = []
        while True:
            try:
                conn, _ = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                break
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.conns.append(conn)
        for conn in list(self.conns):
            while True:
                try:
                    data = conn.recv(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    data = b""
                if not data:
                    self.conns.remove(conn)
                    conn.close()
                    break
                out.append((conn, data))
        return out

    def send(self, peer, data: bytes) -> None:
        try:
            peer.sendall(data)
        except OSError:
            if peer in self.conns:
                self.conns.remove(peer)
                peer.close()

    def broadcast(self, data: bytes, wall_s: float) -> None:
        for conn in list(self.conns):
            self.send(conn, data)

    def close(self) -> None:
        for conn in self.conns:
            conn.close()
        self.sock.close()


_BAUDS = {
    b: getattr(termios, f"B{b}")
    for b in (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1500000, 3000000)
    if hasattr(termios, f"B{b}")
}


class Serial:
    """A serial port in raw mode; the one peer is the device."""

    def __init__(self, device: str, baud: int) -> None:
        if baud not in _BAUDS:
            raise ValueError(f"serial baud {baud} not supported (choose from {', '.join(map(str, _BAUDS))})")
        self.fd = os.open(device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        attrs = termios.tcgetattr(self.fd)
        attrs[0] = 0  # iflag: no translation
        attrs[1] = 0  # oflag
        attrs[2] = termios.CS8 | termios.CREAD | termios.CLOCAL
        attrs[3] = 0  # lflag: raw
        attrs[4] = attrs[5] = _BAUDS[baud]
        termios.tcsetattr(self.fd, termios.TCSANOW, attrs)

    def fileno(self) -> int:
        return self.fd

    def heard(self, peer, wall_s: float) -> None:
        """The device is the one peer."""

    def recv(self, wall_s: float) -> list[tuple[object, bytes]]:
        try:
            data = os.read(self.fd, 4096)
        except (BlockingIOError, InterruptedError):
            return []
        return [(None, data)] if data else []

    def send(self, peer, data: bytes) -> None:
        try:
            os.write(self.fd, data)
        except OSError:
            pass

    def broadcast(self, data: bytes, wall_s: float) -> None:
        self.send(None, data)

    def close(self) -> None:
        os.close(self.fd)


def open_transport(url):
    """A transport for a parsed GCS :class:`LinkUrl` (udpout, udpin, tcpin, serial)."""
    if url.kind == "udpout":
        return UdpOut(url.host, url.port)
    if url.kind == "udpin":
        return UdpIn(url.host, url.port)
    if url.kind == "tcpin":
        return TcpIn(url.host, url.port)
    if url.kind == "serial":
        return Serial(url.host, url.port)
    raise ValueError(f"link {url}: {url.kind} is not a GCS link kind")
