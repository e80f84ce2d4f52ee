"""Fixtures for the plant tests: a `cropwing sim` process on a free port and a minimal HIL client."""

from __future__ import annotations

import socket
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.processes import Child, ChildFailed, cropwing_argv


class SimProcess:
    """A running `cropwing sim` child (a :class:`gcs.processes.Child`, log in ``log_dir``)."""

    def __init__(self, args: list[str], log_dir: Path):
        self.child = Child("sim", cropwing_argv("sim", *args), log_dir / f"sim-{id(self)}.log")
        self.proc = self.child.proc
        self.port = None

    def wait_ready(self, timeout: float = 60.0) -> int:
        try:
            m = self.child.wait_for_line(r"sim: listening on (?:tcp:[\d.]+:(\d+)|serial:)", timeout)
        except ChildFailed as exc:
            raise AssertionError(str(exc)) from None
        self.port = int(m.group(1)) if m.group(1) else 0
        return self.port

    def stop(self) -> tuple[int, str]:
        """Stop it; (exit status, what it printed)."""
        rc = self.child.stop(grace_s=20.0)
        return rc, self.child.stderr_text()


class HilClient:
    """A minimal lockstep responder over TCP (pymavlink framing), as an autopilot would be."""

    def __init__(self, port: int, sysid: int = 1, compid: int = 1):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=30)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.raw = bytearray()
        self.pending: list = []

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def heartbeat(self) -> None:
        self.send(self.mav.heartbeat_encode(1, 0, 0, 0, 0).pack(self.mav))

    def actuators(
        self, time_usec: int, right: float = -0.5259, left: float = -0.5259, throttle: float = 0.79
    ) -> bytes:
        frame = self.mav.hil_actuator_controls_encode(
            time_usec, [right, left, 0.0, throttle] + [0.0] * 12, 129, 1
        ).pack(self.mav)
        self.send(frame)
        return frame

    def next_message(self, timeout: float = 30.0):
        end = time.monotonic() + timeout
        while not self.pending:
            self.sock.settimeout(max(0.01, end - time.monotonic()))
            data = self.sock.recv(65536)
            if not data:
                raise ConnectionError("sim closed the link")
            self.raw += data
            self.pending.extend(self.mav.parse_buffer(data) or [])
        return self.pending.pop(0)

    def next_tick(self, timeout: float = 30.0) -> list:
        """Messages up to and including the next HIL_SENSOR."""
        msgs = []
        while True:
            msg = self.next_message(timeout)
            msgs.append(msg)
            if msg.get_type() == "HIL_SENSOR":
                return msgs

    def close(self) -> None:
        self.sock.close()


@pytest.fixture
def sim_process(tmp_path):
    started: list[SimProcess] = []

    def start(*args: str) -> SimProcess:
        sp = SimProcess(list(args), tmp_path)
        started.append(sp)
        return sp

    yield start
    for sp in started:
        sp.stop()


@pytest.fixture
def hil_client():
    clients: list[HilClient] = []

    def connect(port: int) -> HilClient:
        c = HilClient(port)
        clients.append(c)
        return c

    yield connect
    for c in clients:
        c.close()
