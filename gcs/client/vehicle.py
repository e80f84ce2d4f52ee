"""The scripting GCS: one MAVLink vehicle reached through pymavlink (the I/O shell).

A background thread reads the link, keeps the latest state (heartbeat, home, health, mission
progress), records every packet in both directions to an optional tlog, and hands messages to
subscribers. A second thread sends the GCS HEARTBEAT at 1 Hz, which is what lets a vehicle that
listens learn our address and keeps its GCS-loss failsafe quiet. Mission transfers, commands and
parameters are request/answer exchanges run in the caller's thread with timeouts and retries; their
protocol logic lives in the pure modules :mod:`gcs.client.mission_transfer` and
:mod:`gcs.client.params`.

Units: seconds for timeouts, degrees and metres where a user types them (``wait_ready`` home etc.).
"""

from __future__ import annotations

import asyncio
import queue
import socket
import threading
import time
from collections.abc import AsyncIterator, Callable, Iterable
from dataclasses import dataclass, field

from gcs.client import modes
from gcs.client.mission_transfer import MissionDownload, MissionUpload, Target, TransferFailed
from gcs.client.params import ParamListCollector, ParamRequest, decode, encode
from gcs.client.urls import parse_url
from gcs.mavlink import mavlink, mavutil
from gcs.tlog import TlogWriter
from mavwire.retransmit import RetransmitTimer

#: MAV_CMD_COMPONENT_ARM_DISARM param2 that asks the vehicle to skip its pre-arm checks (MAVLink common)
FORCE_ARM_MAGIC = 21196


def result_name(code: int) -> str:
    """MAV_RESULT ``code`` as its enum name without the prefix (ACCEPTED, DENIED, ...)."""
    entry = mavlink.enums["MAV_RESULT"].get(code)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else str(code)


class VehicleError(RuntimeError):
    """Something the vehicle refused or never answered; the message says what."""


class CommandRejected(VehicleError):
    def __init__(self, command: int, result: int):
        self.command, self.result = command, result
        super().__init__(f"vehicle answered command {command} with {result_name(result)}")


@dataclass
class MissionProgress:
    """Where the vehicle is in its mission (from MISSION_CURRENT and MISSION_ITEM_REACHED)."""

    current: int = -1
    total: int = 0
    state: int = 0
    reached: set[int] = field(default_factory=set)

    @property
    def finished(self) -> bool:
        return self.state == mavlink.MISSION_STATE_COMPLETE


class Vehicle:
    """A connection to one vehicle. Use :func:`connect`; close with :meth:`close` (or ``with``)."""

    def __init__(
        self,
        url: str,
        tlog: str | None = None,
        source_system: int = 255,
        source_component: int = 190,
        heartbeat_hz: float = 1.0,
        record: list | None = None,
        signing_key: bytes | None = None,
    ):
        """``record``: a list that receives every message of the link in both directions, in the
        tlog's order (sent ones parsed back from their bytes, so they equal what a tlog reader sees).
        ``signing_key``: a 32-byte MAVLink 2 secret (:func:`mavwire.signing.read_key_file`): every frame
        sent is signed, and unsigned or badly signed frames from the vehicle are dropped."""
        device = parse_url(url)
        self.url = url
        self._conn = mavutil.mavlink_connection(
            device.device, baud=device.baud, source_system=source_system, source_component=source_component
        )
        if signing_key is not None:
            self._conn.setup_signing(signing_key, sign_outgoing=True)
        self.own_system, self.own_component = source_system, source_component
        _widen_receive_buffer(self._conn)
        self._tlog = TlogWriter(tlog) if tlog else None
        self._record = record
        self._reparser = mavlink.MAVLink(None)
        self._record_lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._state_lock = threading.Lock()
        self._listeners: list[Callable] = []
        self._stop = threading.Event()
        self.target_system: int | None = None
        self.target_component = 1
        self.autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        self.heartbeat = None
        self.home = None
        self.sys_status = None
        self.latest: dict[str, object] = {}
        self.progress = MissionProgress()
        #: the link's round trip as mission and parameter exchanges measure it (shared by all of them)
        self.link_timer = RetransmitTimer()
        self._have_target = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="mavlink-read", daemon=True)
        self._beater = threading.Thread(
            target=self._heartbeat_loop, args=(1.0 / heartbeat_hz,), name="mavlink-heartbeat", daemon=True
        )
        self._reader.start()
        self._beater.start()

    # ----------------------------------------------------------------- link plumbing
    def close(self) -> None:
        self._stop.set()
        for thread in (self._reader, self._beater):
            if thread.is_alive() and thread is not threading.current_thread():
                thread.join(timeout=2.0)
        self._conn.close()
        if self._tlog:
            self._tlog.close()

    def __enter__(self) -> Vehicle:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def send(self, msg) -> None:
        """Send one message (a pymavlink message object) and record it in the tlog."""
        with self._send_lock:
            self._conn.mav.send(msg)
            self._log_packet(msg.get_msgbuf(), None)

    def _log_packet(self, packet: bytes, received) -> None:
        with self._record_lock:
            if self._tlog:
                self._tlog.write(int(time.time() * 1e6), packet)
            if self._record is not None:
                if received is None:
                    parsed = self._reparser.parse_buffer(bytes(packet)) or []
                    self._record.extend(parsed)
                else:
                    self._record.append(received)

    @property
    def local_port(self) -> int | None:
        """The local UDP/TCP port of the link (useful after binding port 0)."""
        port = getattr(self._conn, "port", None)
        try:
            return port.getsockname()[1] if port is not None else None
        except OSError:
            return None

    def _heartbeat_loop(self, period: float) -> None:
        while not self._stop.is_set():
            try:
                self.send(
                    mavlink.MAVLink_heartbeat_message(
                        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
                    )
                )
            except OSError:
                pass  # no peer yet on a listening link, or the link is closing
            self._stop.wait(period)

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self._conn.recv_match(blocking=True, timeout=0.1)
            except (OSError, ValueError):
                if self._stop.is_set():
                    return
                continue
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            self._log_packet(msg.get_msgbuf(), msg)
            self._update_state(msg)
            for listener in list(self._listeners):
                listener(msg)

    def _update_state(self, msg) -> None:
        kind = msg.get_type()
        src = msg.get_srcSystem()
        if (
            kind == "HEARTBEAT"
            and self.target_system is None
            and msg.type != mavlink.MAV_TYPE_GCS
            and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
            and src != 0
        ):
            self.target_system, self.target_component = src, msg.get_srcComponent()
            self.autopilot = msg.autopilot
            self._have_target.set()
        if src != self.target_system:
            return
        with self._state_lock:
            self.latest[kind] = msg
            if kind == "HEARTBEAT" and msg.get_srcComponent() == self.target_component:
                self.heartbeat = msg
            elif kind == "HOME_POSITION":
                self.home = msg
            elif kind == "SYS_STATUS":
                self.sys_status = msg
            elif kind == "MISSION_CURRENT":
                self.progress.current = msg.seq
                self.progress.total = msg.total
                self.progress.state = msg.mission_state
            elif kind == "MISSION_ITEM_REACHED":
                self.progress.reached.add(msg.seq)

    def add_listener(self, callback: Callable) -> Callable[[], None]:
        """Call ``callback(msg)`` from the reader thread for every message; returns the remover."""
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    def subscribe(self, types: str | Iterable[str], callback: Callable) -> Callable[[], None]:
        """Call ``callback(msg)`` for the vehicle's messages of the given type names."""
        wanted = {types} if isinstance(types, str) else set(types)

        def listener(msg):
            if msg.get_srcSystem() == self.target_system and msg.get_type() in wanted:
                callback(msg)

        return self.add_listener(listener)

    async def messages(self, types: str | Iterable[str]) -> AsyncIterator:
        """Async iterator over the vehicle's messages of the given types (for asyncio scripts)."""
        loop = asyncio.get_running_loop()
        inbox: asyncio.Queue = asyncio.Queue()
        remove = self.subscribe(types, lambda msg: loop.call_soon_threadsafe(inbox.put_nowait, msg))
        try:
            while True:
                yield await inbox.get()
        finally:
            remove()

    def _target(self) -> Target:
        if self.target_system is None:
            raise VehicleError("no vehicle heartbeat yet (call wait_heartbeat first)")
        return Target(self.target_system, self.target_component, self.own_system, self.own_component)

    # ----------------------------------------------------------------- readiness
    def wait_heartbeat(self, timeout: float = 15.0) -> None:
        if not self._have_target.wait(timeout):
            raise VehicleError(f"no vehicle heartbeat on {self.url} within {timeout:g} s")

    def wait_ready(self, timeout: float = 30.0, need_gps: bool = True) -> None:
        """Wait for a heartbeat, the home position and, with ``need_gps``, a healthy GPS.

        Asks for HOME_POSITION with REQUEST_MESSAGE every 2 s until it comes (as MAVSDK does).
        """
        end = time.monotonic() + timeout
        self.wait_heartbeat(timeout)
        next_ask = 0.0
        while time.monotonic() < end:
            if self.home is None and time.monotonic() >= next_ask:
                self.send(
                    self._command_long_msg(
                        mavlink.MAV_CMD_REQUEST_MESSAGE, [mavlink.MAVLINK_MSG_ID_HOME_POSITION]
                    )
                )
                next_ask = time.monotonic() + 2.0
            if self.home is not None and (not need_gps or self.gps_ok()):
                return
            time.sleep(0.05)
        missing = "home position" if self.home is None else "GPS health"
        raise VehicleError(f"vehicle not ready within {timeout:g} s: no {missing}")

    def gps_ok(self) -> bool:
        status = self.sys_status
        if status is None:
            return False
        bits = status.onboard_control_sensors_present & status.onboard_control_sensors_health
        return bool(bits & mavlink.MAV_SYS_STATUS_SENSOR_GPS)

    # ----------------------------------------------------------------- vehicle state
    @property
    def armed(self) -> bool:
        hb = self.heartbeat
        return bool(hb and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode(self) -> str:
        hb = self.heartbeat
        return modes.mode_name(hb.custom_mode, self.autopilot) if hb else "UNKNOWN"

    @property
    def home_lla(self) -> tuple[float, float, float] | None:
        """Home from the last HOME_POSITION: (lat, lon deg, alt m AMSL), or None before one came."""
        h = self.home
        return None if h is None else (h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)

    # ----------------------------------------------------------------- commands
    def _command_long_msg(self, command: int, params: list[float]):
        p = list(params) + [0.0] * (7 - len(params))
        return mavlink.MAVLink_command_long_message(
            self.target_system or 0, self.target_component, command, 0, *p
        )

    def command(
        self, command: int, params: list[float] | None = None, timeout: float = 1.0, retries: int = 3
    ) -> int:
        """Send COMMAND_LONG and wait for its COMMAND_ACK; re-send on timeout (same bytes).

        Returns the MAV_RESULT; raises :class:`CommandRejected` unless it is ACCEPTED and
        :class:`VehicleError` when no ack comes after ``retries`` re-sends. IN_PROGRESS restarts
        the wait.
        """
        self._target()
        acks: queue.Queue = queue.Queue()
        remove = self.subscribe("COMMAND_ACK", lambda m: acks.put(m) if m.command == command else None)
        try:
            msg = self._command_long_msg(command, params or [])
            for _ in range(retries + 1):
                self.send(msg)
                deadline = time.monotonic() + timeout
                while (left := deadline - time.monotonic()) > 0:
                    try:
                        ack = acks.get(timeout=left)
                    except queue.Empty:
                        break
                    if ack.result == mavlink.MAV_RESULT_IN_PROGRESS:
                        deadline = time.monotonic() + timeout
                        continue
                    if ack.result != mavlink.MAV_RESULT_ACCEPTED:
                        raise CommandRejected(command, ack.result)
                    return ack.result
            raise VehicleError(f"no COMMAND_ACK for command {command} after {retries + 1} tries")
        finally:
            remove()

    def arm(self, force: bool = False) -> None:
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1, FORCE_ARM_MAGIC if force else 0])

    def disarm(self, force: bool = False) -> None:
        self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [0, FORCE_ARM_MAGIC if force else 0])

    def set_mode(self, name: str) -> None:
        """Switch to mode ``name`` with DO_SET_MODE (raises UnknownMode for a name it lacks)."""
        number = modes.mode_number(name, self.autopilot)
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.autopilot == mavlink.MAV_AUTOPILOT_PX4:
            self.command(mavlink.MAV_CMD_DO_SET_MODE, [base, (number >> 16) & 0xFF, (number >> 24) & 0xFF])
        else:
            self.command(mavlink.MAV_CMD_DO_SET_MODE, [base, number])

    def start_mission(self) -> None:
        """AUTO (MISSION under PX4) from the current item, then MISSION_START, as MAVSDK does."""
        self.set_mode("AUTO")
        self.command(mavlink.MAV_CMD_MISSION_START, [0, 0])

    def return_to_launch(self) -> None:
        try:
            self.command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        except CommandRejected as exc:
            if exc.result != mavlink.MAV_RESULT_UNSUPPORTED:
                raise
            self.set_mode("RTL")

    # ----------------------------------------------------------------- missions
    def _run_exchange(self, exchange):
        """Drive a pure exchange (start / on_message / poll / deadline / done) until it is done."""
        inbox: queue.Queue = queue.Queue()
        remove = self.add_listener(inbox.put)
        try:
            for msg in exchange.start(time.monotonic()):
                self.send(msg)
            while not exchange.done:
                wait = max(0.0, min(exchange.deadline - time.monotonic(), 0.2))
                try:
                    msg = inbox.get(timeout=wait)
                    out = exchange.on_message(msg, time.monotonic())
                except queue.Empty:
                    out = []
                out += exchange.poll(time.monotonic())
                for m in out:
                    self.send(m)
            return exchange
        finally:
            remove()

    def upload_mission(
        self, items: list, mission_type: int = 0, stall_timeout: float = 30.0, window: int = 32
    ) -> None:
        """Upload ``items`` (objects with MISSION_ITEM_INT fields: frame, command, current,
        autocontinue, param1..4, x, y as degE7 ints, z in metres), up to ``window`` items ahead of
        the vehicle's requests (1: strictly one per request); raises TransferFailed when the
        vehicle refuses or ``stall_timeout`` s pass without progress."""
        transfer = MissionUpload(
            items, self._target(), mission_type, self.link_timer, stall_timeout, window=window
        )
        self._run_exchange(transfer)
        if transfer.error:
            raise TransferFailed(transfer.error)

    def download_mission(self, mission_type: int = 0, stall_timeout: float = 30.0, window: int = 32) -> list:
        """The vehicle's items as MISSION_ITEM_INT messages, in seq order (``window`` requests in
        flight); raises TransferFailed on a refusal or after ``stall_timeout`` s without progress."""
        transfer = MissionDownload(self._target(), mission_type, self.link_timer, stall_timeout, window)
        self._run_exchange(transfer)
        if transfer.error:
            raise TransferFailed(transfer.error)
        return transfer.items

    def clear_mission(self, mission_type: int = 0, timeout: float = 1.5, retries: int = 5) -> None:
        self._request_until(
            mavlink.MAVLink_mission_clear_all_message(
                self.target_system, self.target_component, mission_type
            ),
            lambda m: m.get_type() == "MISSION_ACK" and getattr(m, "mission_type", 0) == mission_type,
            timeout,
            retries,
            "MISSION_CLEAR_ALL",
            check=lambda m: m.type == 0,
        )

    def set_current(self, seq: int, timeout: float = 1.5, retries: int = 5) -> None:
        self._request_until(
            mavlink.MAVLink_mission_set_current_message(self.target_system, self.target_component, seq),
            lambda m: m.get_type() == "MISSION_CURRENT" and m.seq == seq,
            timeout,
            retries,
            f"MISSION_SET_CURRENT({seq})",
        )

    def _request_until(
        self, msg, matches: Callable, timeout: float, retries: int, what: str, check: Callable | None = None
    ):
        self._target()
        answers: queue.Queue = queue.Queue()
        remove = self.add_listener(
            lambda m: answers.put(m) if m.get_srcSystem() == self.target_system and matches(m) else None
        )
        try:
            for _ in range(retries + 1):
                self.send(msg)
                try:
                    answer = answers.get(timeout=timeout)
                except queue.Empty:
                    continue
                if check is not None and not check(answer):
                    raise VehicleError(f"vehicle refused {what}")
                return answer
            raise VehicleError(f"no answer to {what} after {retries + 1} tries")
        finally:
            remove()

    def wait_mission_complete(
        self, timeout: float, on_progress: Callable | None = None, poll_s: float = 0.1
    ) -> MissionProgress:
        """Block until MISSION_CURRENT says COMPLETE; ``on_progress(progress)`` on each change."""
        end = time.monotonic() + timeout
        last = None
        while time.monotonic() < end:
            with self._state_lock:
                snapshot = (
                    self.progress.current,
                    self.progress.total,
                    self.progress.state,
                    len(self.progress.reached),
                )
            if snapshot != last and on_progress:
                on_progress(self.progress)
            last = snapshot
            if self.progress.finished:
                return self.progress
            time.sleep(poll_s)
        raise VehicleError(
            f"mission not complete within {timeout:g} s "
            f"(at item {self.progress.current} of {self.progress.total})"
        )

    # ----------------------------------------------------------------- parameters
    def list_params(self, timeout: float = 30.0, quiet_s: float | None = None) -> dict[str, float | int]:
        """All parameters: PARAM_REQUEST_LIST, then PARAM_REQUEST_READ for any index the stream lost
        once it has been quiet for ``quiet_s`` s (default: the link's retransmit timeout)."""
        target = self._target()
        collector = ParamListCollector(self.autopilot)
        inbox: queue.Queue = queue.Queue()
        remove = self.subscribe("PARAM_VALUE", inbox.put)
        try:
            self.send(mavlink.MAVLink_param_request_list_message(target.system, target.component))
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                try:
                    collector.add(inbox.get(timeout=quiet_s or max(0.3, self.link_timer.timeout_s)))
                    if collector.complete:
                        self.param_types = collector.types()
                        return collector.values()
                    continue
                except queue.Empty:
                    pass
                missing = collector.missing()
                if collector.count is None:
                    self.send(mavlink.MAVLink_param_request_list_message(target.system, target.component))
                for index in missing[:10]:
                    self.send(
                        mavlink.MAVLink_param_request_read_message(
                            target.system, target.component, b"", index
                        )
                    )
            raise VehicleError(
                f"parameter list incomplete after {timeout:g} s: "
                f"{len(collector.by_index)} of {collector.count}"
            )
        finally:
            remove()

    def _param_exchange(self, name: str, request, timeout: float, expect: float | None = None):
        exchange = self._run_exchange(ParamRequest(name, request, self.link_timer, timeout, expect))
        if exchange.answer is not None:
            return exchange.answer
        if exchange.other is not None:
            kept = decode(exchange.other.param_value, exchange.other.param_type, self.autopilot)
            raise VehicleError(
                f"vehicle kept {name} at {kept} for {timeout:g} s (value refused or out of range)"
            )
        raise VehicleError(f"no answer for parameter {name} within {timeout:g} s")

    def _read_request(self, name: str):
        target = self._target()
        return mavlink.MAVLink_param_request_read_message(
            target.system, target.component, name.encode("ascii"), -1
        )

    def get_param(self, name: str, timeout: float = 10.0) -> float | int:
        """The value of ``name``; PARAM_REQUEST_READ re-sent on the link's timer for up to ``timeout`` s."""
        answer = self._param_exchange(name, self._read_request(name), timeout)
        return decode(answer.param_value, answer.param_type, self.autopilot)

    def set_param(self, name: str, value: float, timeout: float = 10.0) -> float | int:
        """Set ``name`` to ``value`` and return the value the vehicle echoed.

        Reads the parameter first (for its type), then re-sends PARAM_SET until an echo of the new
        value comes. An echo of another value is not taken as a refusal at once (over a radio it
        may be a late answer to the read); the refusal is reported when ``timeout`` s pass without
        the new value (VehicleError naming the value kept).
        """
        target = self._target()
        current = self._param_exchange(name, self._read_request(name), timeout)
        wire = encode(value, current.param_type, self.autopilot)
        req = mavlink.MAVLink_param_set_message(
            target.system, target.component, name.encode("ascii"), wire, current.param_type
        )
        answer = self._param_exchange(name, req, timeout, expect=wire)
        return decode(answer.param_value, answer.param_type, self.autopilot)


#: UDP receive buffer asked for (bytes; the kernel caps it at net.core.rmem_max)
RECEIVE_BUFFER_BYTES = 4 << 20


def _widen_receive_buffer(conn) -> None:
    """A fast lockstep vehicle bursts telemetry faster than a Python reader drains it; a deep UDP
    buffer keeps the kernel from dropping datagrams (camera shots among them) meanwhile."""
    sock = getattr(conn, "port", None)
    if isinstance(sock, socket.socket) and sock.type == socket.SOCK_DGRAM:
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        except OSError:
            pass  # keep the default buffer


def connect(url: str, tlog: str | None = None, timeout: float = 15.0, **kwargs) -> Vehicle:
    """Open ``url`` and wait for the vehicle's heartbeat (raises VehicleError on timeout)."""
    vehicle = Vehicle(url, tlog=tlog, **kwargs)
    try:
        vehicle.wait_heartbeat(timeout)
    except BaseException:
        vehicle.close()
        raise
    return vehicle
