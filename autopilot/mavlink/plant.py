"""The plant link (docs/hil-link.md): TCP client to the simulator's HIL server (or a serial port).

:class:`TickAssembler` (pure) turns the link's bytes into board ticks (HIL_GPS when due,
BATTERY_STATUS from the plant's power module when it sends one, HIL_STATE_QUATERNION, then
HIL_SENSOR closing it); :class:`PlantLink` is the socket around it, which
sends exactly one HIL_ACTUATOR_CONTROLS per tick, lockstep flag set. The autopilot's clock is the
tick's time_usec. Reconnects when the connection drops. With a signing key it signs what it sends (the
sim started with the same key lets only signed frames step the plant).
"""

from __future__ import annotations

import errno
import socket
from dataclasses import dataclass

from scipy.constants import g as standard_gravity

from autopilot.battery import PowerReading, reading_from_fields
from autopilot.control.api import ActuatorCommand
from autopilot.estimator import TruthSample
from autopilot.link.hilcodec import FrameReader
from autopilot.link.mavconn import TlogFile, new_codec
from autopilot.link.signing import LinkSigning, SigningKey
from autopilot.link.signing import apply as apply_signing
from autopilot.link.transport import Serial
from mavwire.dialect import mav
from mavwire.hil import ELEVON_LEFT, ELEVON_RIGHT, SURFACE_FULL_SCALE_RAD, THROTTLE
from mavwire.links import LinkUrl

RECONNECT_S = 0.5
PLANT_SIGNING_LINK_ID = 0  # the plant link is its own signing channel: the sim sees no other link

#: HIL_STATE_QUATERNION's accelerations are in milli-g (standard gravity)
MG_TO_MPS2 = standard_gravity * 1e-3

MSG_HIL_SENSOR = mav.MAVLINK_MSG_ID_HIL_SENSOR
MSG_HIL_GPS = mav.MAVLINK_MSG_ID_HIL_GPS
MSG_HIL_STATE_QUATERNION = mav.MAVLINK_MSG_ID_HIL_STATE_QUATERNION
MSG_BATTERY_STATUS = mav.MAVLINK_MSG_ID_BATTERY_STATUS


def truth_from_fields(f: tuple) -> TruthSample:
    """HIL_STATE_QUATERNION fields (wire order: time_usec, q[4], p, q, r, lat, lon, alt, vx, vy, vz,
    ind_airspeed, true_airspeed, acc[3]) -> SI units."""
    return TruthSample(
        time_s=f[0] * 1e-6,
        q=(f[1], f[2], f[3], f[4]),
        p=f[5],
        q_rate=f[6],
        r=f[7],
        lat_deg=f[8] * 1e-7,
        lon_deg=f[9] * 1e-7,
        alt_amsl_m=f[10] * 1e-3,
        vel_ned=(f[11] * 0.01, f[12] * 0.01, f[13] * 0.01),
        true_airspeed=f[15] * 0.01,
        ind_airspeed=f[14] * 0.01,
        accel_body=(f[16] * MG_TO_MPS2, f[17] * MG_TO_MPS2, f[18] * MG_TO_MPS2),
    )


def actuator_msg(cmd: ActuatorCommand, time_usec: int, base_mode: int):
    """HIL_ACTUATOR_CONTROLS for ``cmd`` (channels per docs/hil-link.md)."""
    controls = [0.0] * 16
    controls[ELEVON_RIGHT] = max(-1.0, min(1.0, cmd.elevon_right_rad / SURFACE_FULL_SCALE_RAD))
    controls[ELEVON_LEFT] = max(-1.0, min(1.0, cmd.elevon_left_rad / SURFACE_FULL_SCALE_RAD))
    controls[THROTTLE] = max(0.0, min(1.0, cmd.throttle))
    return mav.MAVLink_hil_actuator_controls_message(time_usec, controls, base_mode, 1)


@dataclass(frozen=True, slots=True)
class PlantTick:
    """One closed board tick: its time (us), the ground truth, the HIL_GPS fix info (fix_type,
    eph, epv, satellites) and the power module's BATTERY_STATUS reading when the tick carried them."""

    time_usec: int
    truth: TruthSample
    gps: tuple[int, int, int, int] | None
    battery: PowerReading | None = None


class TickAssembler:
    """Bytes of the plant link in, closed ticks out (pure; both the plant link and the in-process SIL
    use it). ``unexpected`` counts ticks that closed without ground truth (skipped)."""

    def __init__(self) -> None:
        self.restart()
        self._gps: tuple[int, int, int, int] | None = None
        self._battery: PowerReading | None = None
        self._truth: TruthSample | None = None
        self.unexpected = 0

    def restart(self) -> None:
        """A new connection: drop any partial frame (the last truth and fix info stay)."""
        self._reader = FrameReader(
            (
                mav.MAVLINK_MSG_ID_HEARTBEAT,
                MSG_HIL_SENSOR,
                MSG_HIL_GPS,
                MSG_HIL_STATE_QUATERNION,
                MSG_BATTERY_STATUS,
            )
        )

    def feed(self, data: bytes, on_frame=None) -> list[PlantTick]:
        """The ticks ``data`` closes; ``on_frame(raw)`` sees every frame read (for a recording)."""
        ticks = []
        for msgid, f, raw in self._reader.feed(data):
            if on_frame is not None:
                on_frame(raw)
            if msgid == MSG_HIL_STATE_QUATERNION:
                self._truth = truth_from_fields(f)
            elif msgid == MSG_HIL_GPS:
                self._gps = (f[11], f[4], f[5], f[12])  # fix_type, eph, epv, satellites
            elif msgid == MSG_BATTERY_STATUS:
                if f[14] == 0:  # battery id 0: the pack the plant's power module measures
                    self._battery = reading_from_fields(f)
            elif msgid == MSG_HIL_SENSOR:
                if f[15] != 0:
                    continue  # only the primary IMU paces lockstep
                if self._truth is None:
                    self.unexpected += 1  # a tick without ground truth cannot be flown; skip it
                    continue
                ticks.append(PlantTick(f[0], self._truth, self._gps, self._battery))
                self._gps = None
                self._battery = None
        return ticks


class PlantLink:
    """Client side of the HIL link. ``tlog``: optional TlogFile recording both directions;
    ``signing``: the key to sign with (None: unsigned)."""

    def __init__(self, url: LinkUrl, tlog: TlogFile | None = None, signing: SigningKey | None = None) -> None:
        self.url = url
        self.tlog = tlog
        self.sock: socket.socket | None = None
        self._serial: Serial | None = None
        self.connected = False
        self._connecting = False
        self._next_try = 0.0
        self._ticks = TickAssembler()
        self._encoder = new_codec()
        # pymavlink steps the timestamp per frame; a restart starts again from the wall clock
        apply_signing(self._encoder, LinkSigning(signing, PLANT_SIGNING_LINK_ID) if signing else None)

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
                peer = self.sock.getpeername()
            except OSError:
                if wall_s >= self._next_try:
                    self._drop()
                return False
            if peer == self.sock.getsockname():
                # TCP self-connect: retrying a dead port in the ephemeral range can land on the
                # same port as source and destination; that is no plant
                self._drop()
                return False
            self._connecting = False
            return self._up(wall_s)
        return False

    def _up(self, wall_s: float) -> bool:
        self.connected = True
        self._ticks.restart()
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

    def recv(self, wall_s: float, wall_us: int = 0) -> tuple[bytes, list[PlantTick], bool]:
        """Read what is available. Returns (the bytes read, the ticks they closed, lost) where lost
        is True if the connection just dropped."""
        if not self.connected:
            return b"", [], False
        try:
            if self._serial is not None:
                data = b"".join(d for _, d in self._serial.recv(wall_s))
            else:
                data = self.sock.recv(1 << 16)
                if not data:
                    self._drop()
                    return b"", [], True
        except (BlockingIOError, InterruptedError):
            return b"", [], False
        except OSError:
            self._drop()
            return b"", [], True
        if not data:
            return b"", [], False
        record = None if self.tlog is None else (lambda raw: self.tlog.write(wall_us, raw))
        return data, self._ticks.feed(data, record), False
