"""The HIL lockstep server (docs/hil-link.md): the plant behind a MAVLink 2 TCP or serial link.

Pure part: :class:`Lockstep` turns plant samples into tick bytes and incoming frames into at most one
physics advance per tick; it reads no clock and opens no socket. I/O part: :func:`serve` owns the
listening socket (or serial port), pacing (``--speed``), the choice of the plant client, the re-send of
an unanswered tick and the log.

The TCP server accepts and reads every connection; only one, chosen by valid traffic
(:mod:`sim.plant_clients`: a HEARTBEAT or HIL_ACTUATOR_CONTROLS from the autopilot's system id, signed
with ``--signing-key``), is the plant client whose answers step the plant. The others cannot step it;
one that sends no such frame soon is closed. When the client goes, the next connection to send a valid
frame takes over (a restarted autopilot resumes the flight).

One tick: HIL_GPS (when a fix is due) + BATTERY_STATUS (with the fix, when the airframe has a
battery: the plant's power module) + HIL_STATE_QUATERNION + HIL_SENSOR, all with the same time_usec
(BATTERY_STATUS has no time field: it belongs to the tick it arrives in).
The sim then waits for HIL_ACTUATOR_CONTROLS whose time_usec is not older than that tick (older answers
are stale duplicates and are ignored), steps the plant one board period and sends the next tick. Bytes
that do not parse, truncated frames and other messages are counted and ignored. If a tick stays
unanswered for ``resend_s`` of wall time (say, garbage on the line swallowed the answer), the same
bytes are sent again: the answer's time_usec keeps this idempotent.
"""

from __future__ import annotations

import math
import select
import selectors
import socket
import struct
import sys
import time
from dataclasses import dataclass, field

from scipy.constants import g as G

from mavwire.dialect import mav
from mavwire.hil import ELEVON_LEFT, ELEVON_RIGHT, SURFACE_FULL_SCALE_RAD, THROTTLE
from mavwire.signing import LinkSigning
from sim import mavframe as mf
from sim.atmosphere import isa_density
from sim.framing import FrameScanner
from sim.plant import Plant
from sim.plant_clients import QUALIFYING, PeerCounts, PeerFilter
from sim.truthlog import TruthLog

SIM_SYSID = 1
SIM_COMPID = 51
RHO0 = 1.225
#: MAV_MODE_FLAG_SAFETY_ARMED in HIL_ACTUATOR_CONTROLS.mode: the autopilot is armed (the launcher's cue)
ARMED_FLAG = mav.MAV_MODE_FLAG_SAFETY_ARMED
MSG_BATTERY_STATUS = mav.MAVLINK_MSG_ID_BATTERY_STATUS
# BATTERY_STATUS wire order: current_consumed mAh, energy_consumed hJ, temperature cdegC,
# voltages[10] mV, current_battery cA, id, battery_function, type, battery_remaining %, then the
# extensions time_remaining s, charge_state, voltages_ext[4], mode, fault_bitmask
BATTERY_STATUS = struct.Struct("<iih10HhBBBbiB4HBI")
UINT16_MAX = 0xFFFF
INT16_MAX = 0x7FFF


def battery_status_payload(reading) -> bytes:
    """BATTERY_STATUS for a :class:`sim.battery.BatteryReading`, as an analog power module reports the
    pack: the whole-pack voltage in cell 0 (cells unknown: the others UINT16_MAX), current, charge and
    energy used, remaining; temperature unknown (INT16_MAX)."""
    mv = min(max(round(reading.voltage_v * 1000), 0), UINT16_MAX - 1)
    return BATTERY_STATUS.pack(
        max(0, min(2**31 - 1, round(reading.consumed_mah))),
        max(0, min(2**31 - 1, round(reading.consumed_wh * 36.0))),  # 1 Wh = 36 hJ
        INT16_MAX,
        mv,
        *([UINT16_MAX] * 9),
        _i16(reading.current_a * 100),
        0,
        mav.MAV_BATTERY_FUNCTION_ALL,
        mav.MAV_BATTERY_TYPE_LIPO,
        max(0, min(100, round(reading.remaining * 100))),
        0,
        mav.MAV_BATTERY_CHARGE_STATE_UNDEFINED,
        *([0] * 4),
        0,
        0,
    )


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
    connections: int = 0  # times a connection became the plant client
    peers: int = 0  # connections accepted
    frames_read: int = 0  # CRC-checked frames read from every connection
    dropped: int = 0  # of those: not from the autopilot's system id, or (with a key) not signed
    closed: int = 0  # connections closed for sending no autopilot frame in time

    def add_peers(self, counts: PeerCounts) -> None:
        """Take the server's per-connection totals (bad_frames: what no connection's scanner took)."""
        self.peers = counts.peers
        self.frames_read = counts.frames_read
        self.dropped = counts.dropped
        self.closed = counts.closed
        self.bad_frames = counts.garbage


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
        battery = self.plant.battery_reading
        if battery is not None and s.gps is not None:
            out.append(enc.frame(MSG_BATTERY_STATUS, battery_status_payload(battery)))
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
        advanced = self._handle(self._parser.feed(data))
        self.stats.bad_frames = self.bad_frames
        return advanced

    def feed_frames(self, frames: list[mf.Frame]) -> bool:
        """Like :meth:`feed`, for frames already scanned (and filtered) by the server."""
        return self._handle(frames)

    def on_timeout(self) -> bool:
        """The tick went unanswered for a while: unblock a stalled false frame (see FrameScanner)."""
        advanced = self._handle(self._parser.skip_stalled())
        self.stats.bad_frames = self.bad_frames
        return advanced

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
                self._apply(rest[:16], bool(rest[16] & ARMED_FLAG))
                advanced = True
            elif mid == mf.MSG_HIL_ACTUATOR_CONTROLS and advanced:
                self.stats.stale += 1  # a second answer in the same read: the tick is already taken
            else:
                self.stats.unexpected += 1
        return advanced

    def _apply(self, controls: list[float], armed: bool) -> None:
        right, left, thr = controls[ELEVON_RIGHT], controls[ELEVON_LEFT], controls[THROTTLE]
        if all(math.isfinite(v) for v in (right, left, thr)):
            self._cmd = (
                max(-1.0, min(1.0, right)) * SURFACE_FULL_SCALE_RAD,
                max(-1.0, min(1.0, left)) * SURFACE_FULL_SCALE_RAD,
                max(0.0, min(1.0, thr)),
            )
        else:
            self.stats.bad_controls += 1  # hold the last good command
        self.plant.step(*self._cmd, duration=self.board_period, armed=armed)
        self.stats.answers += 1


#: connections held open at once; a new one beyond this closes the oldest that has not qualified
MAX_PEERS = 8
#: wall seconds a send to the plant client may block (a client that stops reading is dropped)
SEND_TIMEOUT_S = 5.0


class TcpEndpoint:
    """A listening socket that accepts and reads every connection, and serves the plant to the one
    chosen by valid traffic (see the module docstring). ``signing``: the check of incoming frames with
    a key (None: no signing); ``clock``: the wall clock (s), for the signing timestamp and the
    qualifying timeout."""

    reconnectable = True

    def __init__(self, host: str, port: int, signing: LinkSigning | None = None, clock=time.monotonic):
        self.server = socket.create_server((host, port))
        self.server.listen(MAX_PEERS)
        self.server.setblocking(False)
        self.address = self.server.getsockname()[:2]
        self.counts = PeerCounts()
        self._signing = signing
        self._clock = clock
        self._t0 = clock()
        self._selector = selectors.DefaultSelector()
        self._selector.register(self.server, selectors.EVENT_READ)
        self._peers: dict[socket.socket, PeerFilter] = {}
        self.client: socket.socket | None = None
        self._frames: list[mf.Frame] = []  # the client's frames not yet taken
        self._heard = False  # the client sent bytes since the last take
        self._lost = False  # the client went since the last take

    def describe(self) -> str:
        return f"tcp:{self.address[0]}:{self.address[1]}"

    def connect(self, timeout: float) -> bool:
        """Serve every connection for up to ``timeout`` s; True once one is the plant client."""
        if self.client is None:
            self._service(timeout)
        return self.client is not None

    def receive(self, timeout: float) -> tuple[list[mf.Frame], bool] | None:
        """Serve every connection for up to ``timeout`` s: (the client's frames that passed, whether
        it sent any bytes), or None when the client has gone."""
        if not self._heard and not self._lost:
            self._service(timeout)
        if self._lost:
            self._lost = False
            return None
        frames, heard = self._frames, self._heard
        self._frames, self._heard = [], False
        return frames, heard

    def skip_stalled(self) -> list[mf.Frame]:
        peer = self._peers.get(self.client)
        return peer.skip_stalled() if peer is not None else []

    def send(self, data: bytes) -> bool:
        """Send to the plant client; False (and the client closed) if it is gone or stopped reading."""
        if self.client is None:
            return False
        try:
            self.client.sendall(data)
            return True
        except OSError:
            self._close(self.client)
            self._lost = False  # the caller learns it from this False
            return False

    def close(self) -> None:
        for sock in list(self._peers):
            self._close(sock)
        self._selector.close()
        self.server.close()

    def _service(self, timeout: float) -> None:
        events = self._selector.select(timeout)
        now = self._clock()
        if self._signing is not None:
            self._signing.advance(now - self._t0)
        for key, _ in events:
            if key.fileobj is self.server:
                self._accept(now)
            elif key.fileobj in self._peers:
                self._read(key.fileobj)
        for sock, peer in list(self._peers.items()):
            if peer.hopeless(now):
                self.counts.closed += 1
                self._close(sock)

    def _accept(self, now: float) -> None:
        try:
            sock, _ = self.server.accept()
        except OSError:  # gone before we took it, or out of descriptors: the next select retries
            return
        sock.settimeout(SEND_TIMEOUT_S)  # reads happen only when select says readable
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if len(self._peers) >= MAX_PEERS:
            waiting = [s for s, p in self._peers.items() if not p.qualified]
            if not waiting:
                sock.close()
                return
            self.counts.closed += 1
            self._close(min(waiting, key=lambda s: self._peers[s].opened_s))
        self._peers[sock] = PeerFilter(now, self.counts, self._signing)
        self._selector.register(sock, selectors.EVENT_READ)
        self.counts.peers += 1

    def _read(self, sock: socket.socket) -> None:
        try:
            data = sock.recv(65536)
        except (BlockingIOError, InterruptedError, TimeoutError):
            return
        except OSError:
            data = b""
        if not data:
            self._close(sock)
            return
        frames = self._peers[sock].feed(data)
        if sock is self.client:
            self._frames += frames
            self._heard = True
            return
        if self.client is None:
            first = next((i for i, f in enumerate(frames) if f.msgid in QUALIFYING), None)
            if first is not None:  # the first connection to speak as the autopilot takes the plant
                self.client = sock
                self._frames, self._heard = frames[first:], True

    def _close(self, sock: socket.socket) -> None:
        self._selector.unregister(sock)
        sock.close()
        del self._peers[sock]
        if sock is self.client:
            self.client = None
            self._frames, self._heard, self._lost = [], False, True


class SerialEndpoint:
    """A serial port (pyserial) for a real board in the loop: one peer, its frames filtered as a TCP
    connection's are. A board that restarts just sends a new HEARTBEAT; an I/O error on the port
    (device gone) ends the run."""

    reconnectable = False

    def __init__(self, device: str, baud: int, signing: LinkSigning | None = None, clock=time.monotonic):
        import serial  # pyserial: only needed with --serial

        self.port = serial.Serial(device, baud, timeout=0, write_timeout=5)
        self.device, self.baud = device, baud
        self.counts = PeerCounts(peers=1)
        self._signing = signing
        self._clock = clock
        self._t0 = clock()
        self._peer = PeerFilter(0.0, self.counts, signing)

    def describe(self) -> str:
        return f"serial:{self.device}:{self.baud}"

    def connect(self, timeout: float) -> bool:
        return True

    def receive(self, timeout: float) -> tuple[list[mf.Frame], bool] | None:
        ready, _, _ = select.select([self.port.fileno()], [], [], timeout)
        if not ready:
            return [], False
        try:
            data = self.port.read(65536)
        except OSError:
            return None
        if self._signing is not None:
            self._signing.advance(self._clock() - self._t0)
        return self._peer.feed(data), bool(data)

    def skip_stalled(self) -> list[mf.Frame]:
        return self._peer.skip_stalled()

    def send(self, data: bytes) -> bool:
        try:
            self.port.write(data)
            return True
        except OSError:
            return False

    def close(self) -> None:
        self.port.close()


#: a tick unanswered for longer than this (wall s) was held by the autopilot (it holds the plant's
#: clock while disarmed): pacing starts again from its answer instead of catching up the wait
HOLD_S = 0.2


class Pacer:
    """Holds sim time to ``speed`` x wall time (None = as fast as possible), measured from the last
    time the plant clock was held: ``--speed 1`` runs in real time from arming, however long the
    aircraft waited disarmed. ``clock`` and ``sleep`` are the wall clock's (s)."""

    def __init__(self, speed: float | None, clock=time.monotonic, sleep=time.sleep):
        self.speed = speed
        self._clock = clock
        self._sleep = sleep
        self._origin: tuple[float, float] | None = None
        self._sent_wall: float | None = None  # when the last tick was let go

    def restart(self) -> None:
        """Measure from the next tick on (a new client should not see a catch-up burst)."""
        self._origin = None

    def wait(self, sim_time_s: float, stop) -> None:
        """Return when the tick at ``sim_time_s`` is due (or ``stop()`` is true)."""
        if self.speed is None:
            return
        now = self._clock()
        held = self._sent_wall is not None and now - self._sent_wall > HOLD_S
        if self._origin is None or held:
            self._origin = (now, sim_time_s)
        wall0, sim0 = self._origin
        due = wall0 + (sim_time_s - sim0) / self.speed
        while not stop():  # in slices, so a slow factor still stops promptly on a signal
            delay = due - self._clock()
            if delay <= 0:
                break
            self._sleep(min(delay, 0.2))
        self._sent_wall = self._clock()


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
            print(
                f"sim: client disconnected at t={plant.truth.time_s:.2f} s; waiting for another",
                file=sys.stderr,
                flush=True,
            )
    core.stats.add_peers(endpoint.counts)
    return core.stats


def _run_connection(core: Lockstep, endpoint, pacer: Pacer, log, duration_s, resend_s, stop) -> str:
    plant = core.plant
    crash_told = plant.crash is not None
    touchdowns_told = len(plant.touchdowns)
    pending = False  # a tick is out and unanswered
    last_activity = time.monotonic()
    while not stop():
        if core.started and not pending:
            if duration_s is not None and plant.truth.time_s >= duration_s - 1e-9:
                return "done"
            pacer.wait(plant.truth.time_s, stop)
            fresh = core.tick_usec == plant.truth.time_usec
            data = core.tick_bytes if fresh else core.make_tick()
            while touchdowns_told < len(plant.touchdowns):
                print(f"sim: {plant.touchdowns[touchdowns_told].describe()}", file=sys.stderr, flush=True)
                touchdowns_told += 1
            if plant.crash is not None and not crash_told:
                # the flight is over; the link stays up, serving the aircraft where it came down
                print(f"sim: {plant.crash.describe()}", file=sys.stderr, flush=True)
                crash_told = True
            if not endpoint.send(data):
                return "disconnected"
            pending, last_activity = True, time.monotonic()
        wait = min(0.2, max(0.0, last_activity + resend_s - time.monotonic()))
        got = endpoint.receive(wait)
        if got is None:
            return "disconnected"
        frames, heard = got
        if heard:
            last_activity = time.monotonic()
            advanced = core.feed_frames(frames)
        elif time.monotonic() - last_activity >= resend_s:
            # quiet for too long: a false frame may be holding real bytes back, or the answer was lost
            last_activity = time.monotonic()
            advanced = core.feed_frames(endpoint.skip_stalled())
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
