"""An emulated board delay on the HIL plant link (`cropwing compare --hil-delay S`).

The paper's HIL trajectories drift from SIL near the turns "due to the delay, inherent to the XMOS
board". Here the delay is emulated in sim time, whole board ticks: the actuator command the autopilot
computes at tick k reaches the plant at tick k + n, so the lockstep stays deterministic at any speed.

:class:`DelayLine` is the pure core; :class:`DelayProxy` is a TCP relay between the autopilot (it
connects to the proxy as if it were the sim) and the sim, rewriting each HIL_ACTUATOR_CONTROLS to
carry the controls of n ticks earlier (time_usec, mode and flags stay those of the current answer).
"""

from __future__ import annotations

import selectors
import socket
import threading
from collections import deque

from gcs.mavlink import mavlink


class DelayLine:
    """First in, first out by ``n`` pushes; until n commands are in, the first one is repeated."""

    def __init__(self, n: int):
        if n < 0:
            raise ValueError(f"delay of {n} ticks is negative")
        self.n = n
        self._queue: deque = deque()

    def push(self, command):
        if self.n == 0:
            return command
        if not self._queue:
            self._queue.extend([command] * self.n)
        self._queue.append(command)
        return self._queue.popleft()


def ticks_for(delay_s: float, board_period_s: float = 0.05) -> int:
    """Whole board ticks of ``delay_s`` (raises ValueError when it is not a multiple or negative)."""
    n = round(delay_s / board_period_s)
    if delay_s < 0 or abs(n * board_period_s - delay_s) > 1e-9:
        raise ValueError(
            f"--hil-delay {delay_s!r} s must be >= 0 and a multiple of the {board_period_s:g} s board period"
        )
    return n


class DelayProxy:
    """Relay sim <-> autopilot on loopback with ``n`` ticks of actuator delay. ``port`` is where the
    autopilot connects; call :meth:`close` to stop (the thread is a daemon)."""

    def __init__(self, sim_port: int, n: int):
        self.line = DelayLine(n)
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.port = self._listener.getsockname()[1]
        self._sim = socket.create_connection(("127.0.0.1", sim_port), timeout=10)
        self._sim.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._encoder = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self._stop = threading.Event()
        self.relayed = 0
        self._thread = threading.Thread(target=self._run, name="hil-delay", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        self._listener.settimeout(30)
        try:
            ap, _ = self._listener.accept()
        except OSError:
            return
        ap.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sel = selectors.DefaultSelector()
        sel.register(ap, selectors.EVENT_READ, "ap")
        sel.register(self._sim, selectors.EVENT_READ, "sim")
        try:
            while not self._stop.is_set():
                for key, _ in sel.select(0.2):
                    data = key.fileobj.recv(1 << 16)
                    if not data:
                        return
                    if key.data == "sim":
                        ap.sendall(data)
                    else:
                        self._sim.sendall(self._rewrite(data))
        except OSError:
            return
        finally:
            sel.close()
            ap.close()

    def _rewrite(self, data: bytes) -> bytes:
        out = []
        for msg in self._parser.parse_buffer(data) or []:
            if msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                delayed = mavlink.MAVLink_hil_actuator_controls_message(
                    msg.time_usec, self.line.push(list(msg.controls)), msg.mode, msg.flags
                )
                out.append(bytes(delayed.pack(self._encoder)))
                self.relayed += 1
            elif msg.get_type() != "BAD_DATA":
                out.append(bytes(msg.get_msgbuf()))
        return b"".join(out)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for sock in (self._listener, self._sim):
            sock.close()
