"""The HIL lockstep server (docs/hil-link.md): the plant behind a MAVLink 2 TCP or serial link.

Pure part: :class:`Lockstep` turns plant samples into tick bytes and incoming bytes into at most one
physics advance per tick; it reads no clock and opens no socket. I/O part: :func:`serve` owns the
listening socket (or serial port), pacing (``--speed``), reconnection, the re-send of an unanswered
tick and the log.

One tick: HIL_GPS (when a fix is due) + HIL_STATE_QUATERNION + HIL_SENSOR, all with the same time_usec.
The sim then waits for HIL_ACTUATOR_CONTROLS whose time_usec is not older than that tick (older answers
are stale duplicates and are ignored), steps the plant one board period and sends the next tick. Bytes
that do not parse, truncated frames and other messages are counted and ignored. If a tick stays
unanswered for ``resend_s`` of wall time (say, garbage on the line swallowed the answer), the same
bytes are sent again: the answer's time_usec keeps this idempotent.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import sys
import time
from dataclasses import dataclass, field

from scipy.constants import g as G

from mavwire.hil import ELEVON_LEFT, ELEVON_RIGHT, SURFACE_FULL_SCALE_RAD, THROTTLE
from sim import mavframe as mf
from sim.atmosphere import isa_density
from sim.framing import FrameScanner
from sim.plant import Plant
from sim.truthlog import TruthLog

SIM_SYSID = 1
SIM_COMPID = 51
RHO0 = 1.225


def _i16(v: float) -> int:
    return max(-32768, min(32767, round(v))) if math.isfinite(v) else 0


def _u16(v: float) -> int:
    return max(0, min(65535, round(v))) if math.isfinite(v) else 0


@dataclass
class LinkStats:
    """Counters reported on exit and in the log header."""

    ticks: int = 0
    answers: int = 0
    bad_frames: int = 0
    unexpected: int = 0
    stale: int = 0
    bad_controls: int = 0
    resent: int = 0
    connections: int = 0


@dataclass
class Lockstep:
    """The pure lockstep core over one plant. ``board_period`` in seconds (a multiple of 0.01)."""

    plant: Plant
    board_period: float = 0.05
    stats: LinkStats = field(default_factory=LinkStats)

    def __post_init__(self) -> None:
        n = round(self.board_period / 0.01)
        if n < 1 or abs(n * 0.01 - self.board_period) > 1e-9:
            raise ValueError(f"board period must be a positive multiple of 0.01 s, got {self.board_period!r}")
        self._enc = mf.Encoder(SIM_SYSID, SIM_COMPID)
        self._parser = FrameScanner()
        self._garbage_before = 0
        self.started = False  # first HEARTBEAT seen on this connection
        self.tick_bytes = b""
        self.tick_usec = -1
        t = self.plant.truth
        self._cmd = (t.elevon_right_rad, t.elevon_left_rad, t.throttle)

    def reset_connection(self) -> None:
        """A new client: forget half-parsed bytes and wait for its HEARTBEAT again."""
        self._garbage_before = self.bad_frames
        self._parser = FrameScanner()
        self.started = False

    def make_tick(self) -> bytes:
        """Encode the current plant sample as this tick's bytes (also kept in ``tick_bytes``).

        A state that does not fit the HIL messages (a value beyond a field's range) is no state an
        aircraft flies in: the plant records it as a crash and the tick carries the grounded state."""
        try:
            data = self._encode()
        except (struct.error, OverflowError, ValueError) as exc:
            self.plant.declare_crash(f"state beyond the HIL message range ({exc})")
            data = self._encode()
        self.tick_bytes = data
        self.tick_usec = self.plant.truth.time_usec
        self.stats.ticks += 1
        return data

    def _encode(self) -> bytes:
        enc = self._enc
        t, s = self.plant.truth, self.plant.sensors
        usec = t.time_usec
        out = []
        if s.gps is not None:
            g = s.gps
            vn, ve, vd = g.velocity_ned_mps
            cog = int(round(math.degrees(g.course_rad) * 100)) % 36000
            out.append(
                enc.frame(
                    mf.MSG_HIL_GPS,
                    mf.HIL_GPS.pack(
                        usec,
                        round(g.lat_deg * 1e7),
                        round(g.lon_deg * 1e7),
                        round(g.alt_amsl_m * 1000),
                        _u16(g.eph_m * 100),
                        _u16(g.epv_m * 100),
                        _u16(g.ground_speed_mps * 100),
                        _i16(vn * 100),
                        _i16(ve * 100),
                        _i16(vd * 100),
                        cog,
                        3,
                        g.satellites,
                        0,
                        0,
                    ),
                )
            )
        # indicated airspeed from the true one and the local density (EAS: no compressibility at these speeds)
        ias = t.airspeed_mps * math.sqrt(isa_density(t.alt_amsl_m) / RHO0)
        sf = t.specific_force_mps2
        vn, ve, vd = t.velocity_ned_mps
        mg = 1000.0 / G
        out.append(
            enc.frame(
                mf.MSG_HIL_STATE_QUATERNION,
                mf.HIL_STATE_QUATERNION.pack(
                    usec,
                    *t.quaternion,
                    t.p_radps,
                    t.q_radps,
                    t.r_radps,
                    round(t.lat_deg * 1e7),
                    round(t.lon_deg * 1e7),
                    round(t.alt_amsl_m * 1000),
                    _i16(vn * 100),
                    _i16(ve * 100),
                    _i16(vd * 100),
                    _u16(ias * 100),
                    _u16(t.airspeed_mps * 100),
                    _i16(sf[0] * mg),
                    _i16(sf[1] * mg),
                    _i16(sf[2] * mg),
                ),
            )
        )
        out.append(
            enc.frame(
                mf.MSG_HIL_SENSOR,
                mf.HIL_SENSOR.pack(
                    usec,
                    *s.accel_mps2,
                    *s.gyro_radps,
                    *s.mag_gauss,
                    s.abs_pressure_hpa,
                    s.diff_pressure_hpa,
                    s.pressure_alt_m,
                    s.temperature_c,
                    0x1FFF,
                    0,
                ),
            )
        )
        return b"".join(out)

    def feed(self, data: bytes) -> bool:
        """Parse incoming bytes; returns True when the current tick has been answered (the plant has
        then advanced one board period). Never raises on link content."""
        return self._handle(self._parser.feed(data))

    def on_timeout(self) -> bool:
        """The tick went unanswered for a while: unblock a stalled false frame (see FrameScanner)."""
        return self._handle(self._parser.skip_stalled())

    @property
    def bad_frames(self) -> int:
        return self._garbage_before + self._parser.garbage

    def _handle(self, msgs: list[mf.Frame]) -> bool:
        advanced = False
        for frame in msgs:
            mid = frame.msgid
            if mid == mf.MSG_HEARTBEAT:
                self.started = True
            elif mid == mf.MSG_HIL_ACTUATOR_CONTROLS and self.started and not advanced:
                time_usec, _flags, *rest = mf.HIL_ACTUATOR_CONTROLS.unpack(frame.payload)
                if time_usec < self.tick_usec:
                    self.stats.stale += 1
                    continue
                self._apply(rest[:16])
                advanced = True
            elif mid == mf.MSG_HIL_ACTUATOR_CONTROLS and advanced:
                self.stats.stale += 1  # a second answer in the same read: the tick is already taken
            else:
                self.stats.unexpected += 1
        self.stats.bad_frames = self.bad_frames
        return advanced

    def _apply(self, controls: list[float]) -> None:
        right, left, thr = controls[ELEVON_RIGHT], controls[ELEVON_LEFT], controls[THROTTLE]
        if all(math.isfinite(v) for v in (right, left, thr)):
            self._cmd = (
                max(-1.0, min(1.0, right)) * SURFACE_FULL_SCALE_RAD,
                max(-1.0, min(1.0, left)) * SURFACE_FULL_SCALE_RAD,
                max(0.0, min(1.0, thr)),
            )
        else:
            self.stats.bad_controls += 1  # hold the last good command
        self.plant.step(*self._cmd, duration=self.board_period)
        self.stats.answers += 1


class TcpEndpoint:
    """One TCP client at a time on a listening socket; others wait in the backlog."""

    reconnectable = True

    def __init__(self, host: str, port: int):
        self.server = socket.create_server((host, port))
        self.server.listen(1)
        self.address = self.server.getsockname()[:2]
        self.conn: socket.socket | None = None

    def describe(self) -> str:
        return f"tcp:{self.address[0]}:{self.address[1]}"

    def connect(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.server], [], [], timeout)
        if not ready:
            return False
        self.conn, _ = self.server.accept()
        self.conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return True

    def fileno(self) -> int:
        return self.conn.fileno()

    def recv(self) -> bytes | None:
        """Bytes received, or None when the client has gone."""
        try:
            data = self.conn.recv(65536)
        except OSError:
            return None
        return data or None

    def send(self, data: bytes) -> bool:
        try:
            self.conn.sendall(data)
            return True
        except OSError:
            return False

    def drop(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None

    def close(self) -> None:
        self.drop()
        self.server.close()


class SerialEndpoint:
    """A serial port (pyserial) for a real board in the loop. A board that restarts just sends a new
    HEARTBEAT; an I/O error on the port (device gone) ends the run."""

    reconnectable = False

    def __init__(self, device: str, baud: int):
        import serial  # pyserial: only needed with --serial

        self.port = serial.Serial(device, baud, timeout=0, write_timeout=5)
        self.device, self.baud = device, baud

    def describe(self) -> str:
        return f"serial:{self.device}:{self.baud}"

    def connect(self, timeout: float) -> bool:
        return True

    def fileno(self) -> int:
        return self.port.fileno()

    def recv(self) -> bytes | None:
        try:
            return self.port.read(65536)
        except OSError:
            return None

    def send(self, data: bytes) -> bool:
        try:
            self.port.write(data)
            return True
        except OSError:
            return False

    def drop(self) -> None:
        """Nothing to drop: the port stays open."""

    def close(self) -> None:
        self.port.close()


class Pacer:
    """Holds sim time to ``speed`` x wall time (None = as fast as possible)."""

    def __init__(self, speed: float | None):
        self.speed = speed
        self._origin: tuple[float, float] | None = None

    def restart(self) -> None:
        """Measure from the next tick on (a new client should not see a catch-up burst)."""
        self._origin = None

    def wait(self, sim_time_s: float, stop) -> None:
        if self.speed is None:
            return
        if self._origin is None:
            self._origin = (time.monotonic(), sim_time_s)
        wall0, sim0 = self._origin
        due = wall0 + (sim_time_s - sim0) / self.speed
        while not stop():  # in slices, so a slow factor still stops promptly on a signal
            delay = due - time.monotonic()
            if delay <= 0:
                return
            time.sleep(min(delay, 0.2))


def serve(
    plant: Plant,
    endpoint,
    board_period: float = 0.05,
    speed: float | None = None,
    log: TruthLog | None = None,
    duration_s: float | None = None,
    resend_s: float = 1.0,
    stop=lambda: False,
) -> LinkStats:
    """Run the lockstep loop until ``stop()`` is true or ``duration_s`` of sim time has passed.

    ``endpoint``: a :class:`TcpEndpoint` or :class:`SerialEndpoint`; ``speed``: sim seconds per wall
    second, None = as fast as possible; ``resend_s``: wall time before an unanswered tick is re-sent.
    """
    core = Lockstep(plant, board_period)
    pacer = Pacer(speed)
    if log is not None:
        log.write(plant.truth)
    while not stop():
        if not endpoint.connect(0.2):
            continue
        core.stats.connections += 1
        core.reset_connection()
        pacer.restart()
        print(f"sim: client connected on {endpoint.describe()}", file=sys.stderr, flush=True)
        outcome = _run_connection(core, endpoint, pacer, log, duration_s, resend_s, stop)
        if outcome == "done":
            break
        if outcome == "disconnected" and not endpoint.reconnectable:
            print(f"sim: lost {endpoint.describe()}", file=sys.stderr, flush=True)
            break
        if outcome == "disconnected":
            endpoint.drop()
            print(
                f"sim: client disconnected at t={plant.truth.time_s:.2f} s; waiting for another",
                file=sys.stderr,
                flush=True,
            )
    return core.stats


def _run_connection(core: Lockstep, endpoint, pacer: Pacer, log, duration_s, resend_s, stop) -> str:
    plant = core.plant
    crash_told = plant.crash is not None
    pending = False  # a tick is out and unanswered
    last_activity = time.monotonic()
    while not stop():
        if core.started and not pending:
            if duration_s is not None and plant.truth.time_s >= duration_s - 1e-9:
                return "done"
            pacer.wait(plant.truth.time_s, stop)
            fresh = core.tick_usec == plant.truth.time_usec
            data = core.tick_bytes if fresh else core.make_tick()
            if plant.crash is not None and not crash_told:
                # the flight is over; the link stays up, serving the aircraft where it came down
                print(f"sim: {plant.crash.describe()}", file=sys.stderr, flush=True)
                crash_told = True
            if not endpoint.send(data):
                return "disconnected"
            pending, last_activity = True, time.monotonic()
        wait = min(0.2, max(0.0, last_activity + resend_s - time.monotonic()))
        ready, _, _ = select.select([endpoint.fileno()], [], [], wait)
        if ready:
            data = endpoint.recv()
            if data is None:
                return "disconnected"
            last_activity = time.monotonic()
            advanced = core.feed(data)
        elif time.monotonic() - last_activity >= resend_s:
            # quiet for too long: a false frame may be holding real bytes back, or the answer was lost
            last_activity = time.monotonic()
            advanced = core.on_timeout()
            if not advanced and pending:
                core.stats.resent += 1
                pending = False  # send the same tick bytes again
        else:
            advanced = False
        if advanced:
            pending = False
            if log is not None:
                log.write(plant.truth)
    return "stopped"
