"""The plant link (docs/hil-link.md): TCP client to the simulator's HIL server (or a serial port).

Assembles each board tick (HIL_GPS when due, HIL_STATE_QUATERNION, then HIL_SENSOR closing it) and
sends exactly one HIL_ACTUATOR_CONTROLS per tick, lockstep flag set. The autopilot's clock is the
tick's time_usec. Reconnects when the connection drops.
"""

from __future__ import annotations

import errno
import math
import socket
import struct

from pymavlink.dialects.v20 import ardupilotmega as mav

from autopilot.control.api import ActuatorCommand
from autopilot.estimator import TruthSample
from autopilot.link.mavconn import TlogFile, new_codec
from autopilot.link.transport import Serial
from autopilot.link.url import LinkUrl

SURFACE_FULL_RAD = math.radians(25.0)
RECONNECT_S = 0.5


def truth_from_msg(m) -> TruthSample:
    """HIL_STATE_QUATERNION -> SI units."""
    return TruthSample(
        time_s=m.time_usec * 1e-6, q=tuple(m.attitude_quaternion), p=m.rollspeed, q_rate=m.pitchspeed,
        r=m.yawspeed, lat_deg=m.lat * 1e-7, lon_deg=m.lon * 1e-7, alt_amsl_m=m.alt * 1e-3,
        vel_ned=(m.vx * 0.01, m.vy * 0.01, m.vz * 0.01), true_airspeed=m.true_airspeed * 0.01)


def actuator_msg(cmd: ActuatorCommand, time_usec: int, base_mode: int):
    """HIL_ACTUATOR_CONTROLS for ``cmd`` (channels per docs/hil-link.md)."""
    controls = [0.0] * 16
    controls[0] = max(-1.0, min(1.0, cmd.elevon_right_rad / SURFACE_FULL_RAD))
    controls[1] = max(-1.0, min(1.0, cmd.elevon_left_rad / SURFACE_FULL_RAD))
    controls[3] = max(0.0, min(1.0, cmd.throttle))
    return mav.MAVLink_hil_actuator_controls_message(time_usec, controls, base_mode, 1)


class PlantLink:
    """Client side of the HIL link. ``tlog``: optional TlogFile recording both directions."""

    def __init__(self, url: LinkUrl, tlog: TlogFile | None = None) -> None:
        self.url = url
        self.tlog = tlog
        self.sock: socket.socket | None = None
        self._serial: Serial | None = None
        self.connected = False
        self._connecting = False
        self._next_try = 0.0
        self._codec = new_codec()
        self._encoder = new_codec()
        self._gps: tuple[int, int, int, int] | None = None
        self._truth: TruthSample | None = None
        self.bad_frames = 0
        self.unexpected = 0
        self.ticks = 0
        self.last_rx_wall = 0.0
        self.pending_usec: int | None = None  # tick received, not yet answered

    def fileno(self) -> int:
        if self._serial is not None:
            return self._serial.fileno()
        return self.sock.fileno() if self.sock is not None else -1

    # -- connection ---------------------------------------------------------------------------
    def maintain(self, wall_s: float) -> bool:
        """Start or finish connecting; True when the connection just came up."""
        if self.connected:
            return False
        if self.url.kind == "serial":
            if self._serial is None and wall_s >= self._next_try:
                self._next_try = wall_s + RECONNECT_S
                try:
                    self._serial = Serial(self.url.host, self.url.port)
                except OSError:
                    return False
                return self._up(wall_s)
            return False
        if self.sock is None:
            if wall_s < self._next_try:
                return False
            self._next_try = wall_s + RECONNECT_S
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self.sock.setblocking(False)
            self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            err = self.sock.connect_ex((self.url.host, self.url.port))
            if err not in (0, errno.EINPROGRESS):
                self._drop()
                return False
            self._connecting = True
        if self._connecting:
            err = self.sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
            if err != 0:
                self._drop()
                return False
            try:
                self.sock.getpeername()
            except OSError:
                if wall_s >= self._next_try:
                    self._drop()
                return False
            self._connecting = False
            return self._up(wall_s)
        return False

    def _up(self, wall_s: float) -> bool:
        self.connected = True
        self.last_rx_wall = wall_s
        self._codec = new_codec()
        self.pending_usec = None
        return True

    def _drop(self) -> None:
        if self.sock is not None:
            self.sock.close()
        if self._serial is not None:
            self._serial.close()
        self.sock = None
        self._serial = None
        self.connected = False
        self._connecting = False

    def close(self) -> None:
        self._drop()

    # -- traffic ------------------------------------------------------------------------------
    def send(self, msg, wall_us: int = 0) -> None:
        data = bytes(msg.pack(self._encoder))
        if self.tlog is not None:
            self.tlog.write(wall_us, data)
        try:
            if self._serial is not None:
                self._serial.send(None, data)
            elif self.sock is not None:
                self.sock.sendall(data)
        except OSError:
            self._drop()

    def recv(self, wall_s: float, wall_us: int = 0) -> tuple[list[tuple[int, TruthSample, object]], bool]:
        """Read what is available. Returns ([(time_usec, truth, gps or None)] per closed tick,
        lost) where lost is True if the connection just dropped."""
        if not self.connected:
            return [], False
        try:
            if self._serial is not None:
                chunks = [d for _, d in self._serial.recv(wall_s)]
                data = b"".join(chunks)
            else:
                data = self.sock.recv(1 << 16)
                if not data:
                    self._drop()
                    return [], True
        except (BlockingIOError, InterruptedError):
            return [], False
        except OSError:
            self._drop()
            return [], True
        if not data:
            return [], False
        self.last_rx_wall = wall_s
        try:
            msgs = self._codec.parse_buffer(data) or []
        except (mav.MAVError, struct.error, ValueError, IndexError, TypeError):
            self.bad_frames += 1
            self._codec = new_codec()
            return [], False
        ticks = []
        for m in msgs:
            kind = m.get_type()
            if self.tlog is not None and kind != "BAD_DATA":
                self.tlog.write(wall_us, bytes(m.get_msgbuf()))
            if kind == "HIL_STATE_QUATERNION":
                self._truth = truth_from_msg(m)
            elif kind == "HIL_GPS":
                self._gps = (m.fix_type, m.eph, m.epv, m.satellites_visible)
            elif kind == "HIL_SENSOR":
                if m.id != 0:
                    continue
                if self._truth is None:
                    self.unexpected += 1  # a tick without ground truth cannot be flown; skip it
                    continue
                ticks.append((m.time_usec, self._truth, self._gps))
                self._gps = None
                self.ticks += 1
            elif kind == "BAD_DATA":
                self.bad_frames += 1
            elif kind != "HEARTBEAT":
                self.unexpected += 1
        return ticks, False
