"""The vehicle core: request -> commander -> navigator -> guidance -> control, with no I/O.

The I/O shell (autopilot/loop.py, or the in-process SIL) feeds it decoded MAVLink messages with
their sender, plant ticks and the two clocks, and sends what it returns. Each outbound message is an
:class:`Out`: to one partner (the request's sender), to every peer of one link, or to every link.
The wall clock is passed in, never read, so the core runs identically in a unit test.

The vehicle routes and composes: a command is decoded into a typed request and answered by the stage
that owns it (autopilot/requests.py), mission and parameter messages go to their protocols
(autopilot/mavlink/), and each board tick runs navigator -> guidance -> control.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from autopilot import commander as cmdr
from autopilot.battery import BatteryMonitor
from autopilot.camera import DistanceTrigger
from autopilot.commander import Commander, Health, PlantVerdict
from autopilot.control.api import ActuatorCommand, Controller, Setpoint
from autopilot.control.figures import TubeErrorLog, named_values, status_text
from autopilot.envelope import Envelope, Limits
from autopilot.estimator import Estimate, Estimator
from autopilot.fence_guard import FenceGuard, FenceStep, Response
from autopilot.geo import LocalFrame
from autopilot.guidance import LAWS
from autopilot.guidance.ground_speed import airspeed_for_ground_speed
from autopilot.mavlink import requests as rq
from autopilot.mavlink import telemetry as tm
from autopilot.mavlink.camera import shot_messages
from autopilot.mavlink.files import VehicleFiles
from autopilot.mavlink.ftp import FtpServer
from autopilot.mavlink.logs import LogProtocol
from autopilot.mavlink.mission import MissionProtocol
from autopilot.mavlink.params import ParamProtocol
from autopilot.mavlink.plant import PlantTick, actuator_msg
from autopilot.mavlink.statustext import StatusTexts
from autopilot.mission.fence_store import FenceStore, RallyStore
from autopilot.mission.store import MissionStore
from autopilot.modes import Identity, Mode
from autopilot.navigator import Navigator
from autopilot.navigator.base import CurrentChanged, ItemReached, Landed, NavStep, Terminate, Text
from autopilot.navigator.phases import ON_GROUND as ON_GROUND_PHASES
from autopilot.navigator.phases import THROTTLE_OFF as FINAL_LANDING_PHASES
from autopilot.onboard_logs import OnboardLogs
from autopilot.outputs import AuxOutputs
from autopilot.params import CONTROL_PARAMS, Params
from autopilot.phase_control import cut_throttle, ground_command, phase_of, phase_setpoint
from autopilot.requests import route
from autopilot.restart import FlightRecord, Resume, resume
from autopilot.termination import TERMINATED_OUTPUT
from mavwire.dialect import mav

RECORD_LINK = -1  # the tlog: a link without a socket and without a wall-clock rate cap
BOARD_PERIOD_S = 0.05
FIGURES_PERIOD_S = 10.0
INFO, NOTICE, WARNING = mav.MAV_SEVERITY_INFO, mav.MAV_SEVERITY_NOTICE, mav.MAV_SEVERITY_WARNING


@dataclass(frozen=True, slots=True)
class Out:
    """An outbound message. link None: every link; addr None: every peer of ``link``."""

    link: int | None
    addr: object | None
    msg: object


class QpFallbackReport:
    """When to tell the operator that the controller's QP fell back: at the first fallback and at
    every hundredth after."""

    def __init__(self) -> None:
        self._reported = 0

    def text(self, status) -> str | None:
        if status.qp_fallbacks <= self._reported:
            return None
        first = self._reported == 0
        self._reported = status.qp_fallbacks
        if first or status.qp_fallbacks % 100 == 0:
            return f"QP fallback: {status.qp_fallbacks} of {status.qp_solves} solves"
        return None


class FiguresReport:
    """When to put the controller's measured figures on the wire (autopilot.control.figures): every
    FIGURES_PERIOD_S of HIL time while armed, so a flight that never completes still reports, and once
    when the mission completes."""

    def __init__(self) -> None:
        self._next_s = FIGURES_PERIOD_S
        self._completed = False

    def due(self, time_s: float, mission_complete: bool) -> bool:
        if mission_complete and not self._completed:
            self._completed = True
            return True
        if time_s >= self._next_s:
            self._next_s = time_s + FIGURES_PERIOD_S
            return True
        return False


def _beside(mission_path, kind: str):
    """The state file of ``kind`` beside the mission file (mission.json: mission.fence.json; None: in
    memory only)."""
    return None if mission_path is None else mission_path.with_name(f"{mission_path.stem}.{kind}.json")


class Vehicle:
    """One MAVLink vehicle. ``make_controller(params) -> Controller`` rebuilds the controller when a
    control parameter changes; ``save_params()`` persists after a successful PARAM_SET;
    ``guidance``: the name of the guidance law (autopilot.guidance.LAWS); ``save_flight(record)``
    persists a changed :class:`~autopilot.restart.FlightRecord`; ``restored``: the record a killed
    autopilot left, taken up at the plant's first tick (:func:`autopilot.restart.resume`)."""

    def __init__(
        self,
        params: Params,
        store: MissionStore,
        identity: Identity,
        make_controller,
        estimator: Estimator,
        links: list[int],
        save_params=lambda: None,
        wall_unix_start_s: float = 0.0,
        guidance: str = "vector_field",
        save_flight=lambda record: None,
        restored: FlightRecord | None = None,
    ) -> None:
        self.params = params
        self.store = store
        self.identity = identity
        self._make_controller = make_controller
        self.controller: Controller = make_controller(params)
        self.estimator = estimator
        self.links = list(links)
        self._save_params = save_params
        self._wall_unix_start = wall_unix_start_s
        self.commander = Commander()
        self.camera = DistanceTrigger()
        self.camera.set_distance(params["CAM_TRIGG_DIST"])
        self.outputs = AuxOutputs()
        self.navigator = Navigator(params, self.camera, identity, self.outputs)
        self.terminated = False  # DO_FLIGHTTERMINATION: throttle off, surfaces neutral from now on
        #: PREFLIGHT_REBOOT_SHUTDOWN accepted (autopilot/restart.py): the shell rebuilds the core
        self.reboot_requested = False
        self._built_law = guidance
        self.guidance = self._law()
        self.envelope = Envelope()
        self.streams = {link: tm.StreamSet() for link in self.links}
        self._outbox: list[Out] = []
        self._after_ack: list = []  # replies to the command being answered, sent after its ack
        #: the geofence and rally points (mission types FENCE and RALLY), persisted beside the mission
        self.fence = FenceGuard(
            FenceStore(_beside(store.path, "fence")), RallyStore(_beside(store.path, "rally"))
        )
        self.mission = MissionProtocol(
            store,
            self.set_current,
            self.statustext,
            {mav.MAV_MISSION_TYPE_FENCE: self.fence.fence, mav.MAV_MISSION_TYPE_RALLY: self.fence.rally},
        )
        self.paramproto = ParamProtocol(params, identity, self._param_changed, self.statustext)
        #: the onboard logs (the shell adds its tlog); served by LOG_* and by MAVFTP under /logs
        self.onboard_logs = OnboardLogs()
        self.ftp = FtpServer(VehicleFiles(params, self.onboard_logs))
        self.logproto = LogProtocol(self.onboard_logs, 1 if identity is Identity.ARDUPILOT else 0)
        self._texts = StatusTexts()
        self._armed_at_s: float | None = None  # HIL time of the first armed tick
        self.frame: LocalFrame | None = None
        self.estimate: Estimate | None = None
        self.time_s = 0.0
        self.gps = (0, 9999, 9999, 0)
        #: the power module's latest reading and the battery failsafe level (autopilot/battery.py)
        self.battery = BatteryMonitor()
        self.actuators: ActuatorCommand | None = None
        self.nav = tm.NavStatus()
        #: the guidance's last course reference (rad), None before the first
        self._course_ref: float | None = None
        self._setpoint: Setpoint | None = None
        self._ticks = 0
        self._qp_report = QpFallbackReport()
        self._figures_report = FiguresReport()
        self._tube_log = TubeErrorLog()  # x - z per MPC tick, to the onboard log only
        self._controller_dirty = False
        self._controller_idle = False  # the last tick was held on the ground (the controller not run)
        self._plant_connected = False
        self._pending_usec: int | None = None  # tick received, not yet answered
        self._save_flight = save_flight
        self._restored = restored  # consumed by the first tick
        self._flight_saved = restored
        for problem in (self.fence.fence.load(), self.fence.rally.load()):
            if problem:
                self.statustext(f"{problem}; not loaded", WARNING)

    @property
    def plant_ok(self) -> bool:
        return self.commander.plant_ok

    # ================================================================ inbound messages
    def handle(self, link: int, addr, msg, wall_s: float) -> list[Out]:
        """Answer one message from (link, addr)."""
        kind = msg.get_type()
        target = getattr(msg, "target_system", 0)
        if target not in (0, 1) and kind not in ("HEARTBEAT",):
            return self._drain()
        if kind == "HEARTBEAT":
            if msg.type == mav.MAV_TYPE_GCS or msg.autopilot == mav.MAV_AUTOPILOT_INVALID:  # a GCS or an API
                self.commander.gcs_heartbeat(wall_s)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            if getattr(msg, "target_component", 0) in (0, 1):
                self._command(link, addr, msg)
        elif kind == "SET_MODE":
            request = rq.decode_set_mode(msg, self.identity, self.navigator.modes)
            if isinstance(request, rq.Refused):
                self.statustext(request.reason)
            else:
                route(self, link, request)
        elif kind.startswith("MISSION_"):
            partner = (link, addr)
            for reply in self.mission.handle(
                msg, partner, msg.get_srcSystem(), msg.get_srcComponent(), wall_s
            ):
                self._outbox.append(Out(reply.partner[0], reply.partner[1], reply.msg))
            self._sync_mission()
            if kind == "MISSION_SET_CURRENT":
                self.send_mission_current()
        elif kind.startswith("PARAM_"):
            for reply in self.paramproto.handle(msg):
                # a set value goes to everyone, so every GCS stays in step
                dest = (None, None) if kind == "PARAM_SET" else (link, addr)
                self._outbox.append(Out(dest[0], dest[1], reply))
        elif kind == "FILE_TRANSFER_PROTOCOL":
            if msg.target_component in (0, 1):
                src = (msg.get_srcSystem(), msg.get_srcComponent())
                for payload in self.ftp.handle((link, addr, *src), msg.payload):
                    reply = mav.MAVLink_file_transfer_protocol_message(0, src[0], src[1], list(payload))
                    self._outbox.append(Out(link, addr, reply))
        elif kind.startswith("LOG_"):
            if getattr(msg, "target_component", 0) in (0, 1):
                for partner, reply in self.logproto.handle(msg, (link, addr)):
                    self._outbox.append(Out(partner[0], partner[1], reply))
        elif kind == "REQUEST_DATA_STREAM":
            if link in self.streams:
                self.streams[link].set_data_stream(
                    msg.req_stream_id, msg.req_message_rate, bool(msg.start_stop)
                )
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:
                self._outbox.append(
                    Out(link, addr, mav.MAVLink_timesync_message(int(self.time_s * 1e9), msg.ts1))
                )
        return self._drain()

    def _drain(self) -> list[Out]:
        self._persist_flight()
        out, self._outbox = self._outbox, []
        return out

    def send(self, msg) -> None:
        self._outbox.append(Out(None, None, msg))

    def statustext(self, text: str, severity: int = NOTICE) -> None:
        """``text`` to every link, in chunks when longer than one STATUSTEXT holds."""
        for msg in self._texts.messages(text, severity):
            self.send(msg)

    # ================================================================ commands
    def _command(self, link, addr, msg) -> None:
        """Decode, route to the stage that owns the request (autopilot/requests.py), ack."""
        request = rq.decode_command(msg, self.identity)
        if isinstance(request, rq.Refused):
            if request.reason:
                self.statustext(request.reason)
            result = request.result
        else:
            result = route(self, link, request)
        ack = mav.MAVLink_command_ack_message(
            msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
        self._outbox.append(Out(link, addr, ack))
        for reply in self._after_ack:
            self._outbox.append(Out(link, addr, reply))
        self._after_ack.clear()

    def after_ack(self, msg) -> None:
        self._after_ack.append(msg)

    # ================================================================ modes
    def health(self) -> Health:
        """What the pre-arm checks look at (autopilot.commander.prearm_failures)."""
        e = self.estimate
        finite = False
        if e is not None:
            values = [e.lat_deg, e.lon_deg, e.alt_amsl_m]
            for v in dataclasses.astuple(e.state):
                values.extend(v if isinstance(v, tuple) else (v,))
            finite = all(math.isfinite(v) for v in values)
        return Health(
            self.commander.plant_ok,
            e is not None,
            self.frame is not None,
            estimate_ok=finite,
            mission_ok=self.commander.mode != Mode.AUTO or bool(self.store.items),
        )

    def switch(self, mode: Mode) -> None:
        """The commander switches to ``mode``; the navigator anchors its path at the estimate now."""
        changed = self.commander.set_mode(mode)
        self._setpoint = None
        if mode == Mode.AUTO:
            self._sync_mission()
        self.navigator.rally_points = self.fence.rally_points(self.frame, self.params["RTL_ALT"])
        self._nav_step(self.navigator.enter(mode, self.estimate))
        if changed:
            self.statustext(f"mode {self.navigator.mode_name(mode)}", INFO)
            self.heartbeat_now()
            self.send_mission_current()

    def _nav_step(self, step: NavStep) -> None:
        """Send the navigator's reports and switch to the mode it asks for."""
        for report in step.reports:
            if isinstance(report, ItemReached):
                self.send(mav.MAVLink_mission_item_reached_message(report.seq))
            elif isinstance(report, Text):
                self.statustext(report.text, report.severity)
            elif isinstance(report, CurrentChanged):
                self.send_mission_current()
            elif isinstance(report, Terminate):
                self.terminate_flight()
            elif isinstance(report, Landed):
                self._auto_disarm()
        if step.next_mode is not None:
            self.switch(step.next_mode)

    def _auto_disarm(self) -> None:
        """A landing came to rest: disarm (the plant is held from now on)."""
        result, _ = self.commander.disarm(flying=False)
        if result == mav.MAV_RESULT_ACCEPTED:
            self.statustext("landed: disarmed", INFO)
            self.heartbeat_now()

    @property
    def phase(self):
        """The take-off or landing phase flown now (autopilot/navigator/phases.py), None: neither."""
        return phase_of(self.navigator.target)

    def set_current(self, seq: int) -> int:
        self._sync_mission()
        now, step = self.navigator.set_current(seq, self.commander.mode, self.estimate)
        self._nav_step(step)
        return now

    def terminate_flight(self) -> None:
        if not self.terminated:
            self.terminated = True
            self.statustext("flight termination: throttle off, surfaces neutral", mav.MAV_SEVERITY_CRITICAL)

    def move_home(self, frame: LocalFrame) -> None:
        self.frame = frame
        self.navigator.forget_mission()
        self._sync_mission()
        self.send(tm.build(tm.HOME_POSITION, self.snapshot()))

    def _sync_mission(self) -> None:
        """Load a new mission into the navigator (once home is known to place its items)."""
        if not self.navigator.sync(self.store, self.frame):
            return
        if self.commander.mode == Mode.AUTO:
            self.switch(Mode.AUTO if self.store.items else Mode.LOITER)
        self.send_mission_current()

    def send_mission_current(self) -> None:
        self.send(tm.build(tm.MISSION_CURRENT, self.snapshot()))

    def heartbeat_now(self) -> None:
        self.send(tm.build(tm.HEARTBEAT, self.snapshot()))

    def apply_fence(self, step: FenceStep) -> None:
        """Carry out what a fence check asks (autopilot/fence_guard.py): its texts, then its response."""
        for text, severity in step.texts:
            self.statustext(text, severity)
        before = self.commander.mode
        if step.response is Response.RTL:
            if before != Mode.RTL:
                self.switch(Mode.RTL)
        elif step.response is Response.GUIDED:
            self.navigator.set_guided_target(*step.target)
            self.switch(Mode.GUIDED)  # entered again even if already GUIDED: the target moved
        elif step.response is Response.PREVIOUS_MODE:
            self.switch(step.mode)
        if step.response in (Response.RTL, Response.GUIDED):
            self.fence.recovery(self.commander.mode, before)

    def booted(self, text: str) -> list[Out]:
        """The shell (re)built this core over links already open: ``text`` and a HEARTBEAT to every
        link at once (as ArduPilot's boot banner), so ground stations see the new core now."""
        self.statustext(text, INFO)
        self.heartbeat_now()
        return self._drain()

    # ================================================================ parameters
    def _law(self):
        """The guidance law GUID_LAW names (0: the one the vehicle was built with)."""
        code = int(self.params["GUID_LAW"])
        return LAWS[self._built_law if code == 0 else LAWS.name_of(code)](self.params)

    def _param_changed(self, name: str) -> None:
        if name == "GUID_LAW":
            self.guidance = self._law()
        elif name in CONTROL_PARAMS:
            self._controller_dirty = True
        elif name == "CAM_TRIGG_DIST":
            self.camera.set_distance(self.params[name])
        elif name.startswith("EST_"):
            self.estimator.retune(self.params)
        self._save_params()

    # ================================================================ the plant link
    def plant_connected(self, wall_s: float) -> None:
        """The plant link's connection came up (it counts as up only on its first tick)."""
        self._plant_connected = True
        self._pending_usec = None
        self.commander.plant_connected(wall_s)

    def plant_lost(self) -> list[Out]:
        """The plant link's connection dropped."""
        self._plant_connected = False
        return self.set_plant(False)

    def set_plant(self, connected: bool) -> list[Out]:
        if self.commander.set_plant(connected):
            if connected:
                self.statustext("plant link up", INFO)
            else:
                self.statustext("plant link lost: holding", WARNING)
        return self._drain()

    def plant_heard(self, ticks: int, wall_s: float) -> list[Out]:
        """Bytes came from the plant at ``wall_s``, closing ``ticks`` ticks (each then goes to
        :meth:`observe` and waits for its answer, :attr:`answer_due`)."""
        self.commander.plant_heard(wall_s, ticks)
        if ticks and not self.commander.plant_ok:
            self.set_plant(True)
        return self._drain()

    @property
    def answer_due(self) -> bool:
        """A tick waits for its answer and the vehicle is armed (disarmed, the plant is held)."""
        return self._pending_usec is not None and self.commander.armed

    def observe(self, tick: PlantTick) -> list[Out]:
        """Take one plant tick's truth (and HIL_GPS fix info when the tick carried one)."""
        if tick.gps is not None:
            self.gps = tick.gps
        sample = tick.truth
        taken = self._take_up_record(sample) if self._restored is not None else None
        if self.frame is None:
            # at rest at the first fix it is on the ground, and home is there (as ArduPilot sets it)
            at_rest = math.sqrt(sum(v * v for v in sample.vel_ned)) < cmdr.REST_SPEED_MPS
            agl = 0.0 if at_rest else self.params["HOME_AGL"]
            self.statustext(f"home set, {agl:g} m below the first fix", INFO)
            self.move_home(LocalFrame(sample.lat_deg, sample.lon_deg, sample.alt_amsl_m - agl))
        self.estimate = self.estimator.update(sample, self.frame)
        self.time_s = sample.time_s
        self._pending_usec = tick.time_usec
        state = self.estimate.state
        speed = math.sqrt(sum(v * v for v in state.velocity_ned_mps))
        if taken is not None:
            self._resume(taken)
        expect_ground = self.phase in ON_GROUND_PHASES
        if self.commander.check_crash(state.altitude_m, speed, self.params["CRASH_AGL"], expect_ground):
            self._report_crash()
        self.commander.track_ground(state.altitude_m, speed, self.params["CRASH_AGL"])
        if tick.battery is not None:
            level = self.battery.update(tick.battery, sample.time_s, self.params)
            if level is not None:
                cmdr.battery_failsafe(self, level)
        return self._drain()

    # ================================================================ surviving a restart
    def _persist_flight(self) -> None:
        """Hand the flight record to ``save_flight`` when home, the current item, arming or a DO item's
        airspeed or camera distance changed (a tuple compare per event; a write only on a change)."""
        if self.frame is None:
            return  # no home yet (or a restored record not yet taken up): nothing to keep
        f = self.frame
        record = FlightRecord(
            (f.lat_deg, f.lon_deg, f.alt_m),
            self.navigator.mission.seq,
            self.commander.armed,
            self.time_s,
            self.navigator.speed_mps,
            self.camera.distance_m,
        )
        if not record.same_flight_state(self._flight_saved):
            self._flight_saved = record
            self._save_flight(record)

    def _take_up_record(self, sample) -> Resume | None:
        """At the first tick after a restart: keep the recorded home if the record belongs to this
        plant's flight (:func:`autopilot.restart.resume`)."""
        record, self._restored = self._restored, None
        speed = math.sqrt(sum(v * v for v in sample.vel_ned))
        taken = resume(
            record,
            sample.time_s,
            sample.alt_amsl_m,
            speed,
            self.params["CRASH_AGL"],
            cmdr.REST_SPEED_MPS,
            self.params["RESTART_MODE"],
        )
        if taken is not None:
            # home and the item in place before anything is reported, so no ground station sees the
            # mission at item 0 in between
            self.frame = LocalFrame(*taken.home)
            self.navigator.forget_mission()
            if self.navigator.sync(self.store, self.frame) and self.store.items:
                self.navigator.set_current(
                    min(taken.seq, len(self.store.items) - 1), self.commander.mode, None
                )
            self.navigator.speed_mps = taken.speed_mps
            self.camera.set_distance(taken.camera_m)
            self.statustext(f"restart: home and mission item {self.navigator.mission.seq} kept", INFO)
            self.send(tm.build(tm.HOME_POSITION, self.snapshot()))
            self.send_mission_current()
        return taken

    def _resume(self, taken: Resume) -> None:
        """If the aircraft is flying, arm and fly on in RESTART_MODE (from the kept item in AUTO)."""
        if taken.fly_in is None:
            return
        result, _ = self.commander.arm(self.health(), force=False)
        if result == mav.MAV_RESULT_ACCEPTED:
            self.statustext(f"restart in flight: armed, {self.navigator.mode_name(taken.fly_in)}", WARNING)
            self.heartbeat_now()
            self.switch(taken.fly_in)

    def _report_crash(self) -> None:
        e = self.estimate
        s = e.state
        self.statustext(
            f"CRASH t={self.time_s:.1f}s {e.lat_deg:.5f},{e.lon_deg:.5f} N{s.north_m:.0f} E{s.east_m:.0f}",
            mav.MAV_SEVERITY_CRITICAL,
        )
        self.statustext("disarmed: on the ground", WARNING)
        self.heartbeat_now()

    def guide(self) -> None:
        """The navigation/guidance half of a board tick (runs every GUID_PERIOD)."""
        every = max(1, int(round(self.params["GUID_PERIOD"] / BOARD_PERIOD_S)))
        if self._setpoint is None or self._ticks % every == 0:
            self._guide()
        self._ticks += 1

    def actuate(self) -> tuple[object, list[Out]]:
        """The control half of a board tick: the controller on the current setpoint. Returns the
        HIL_ACTUATOR_CONTROLS answering the tick observed last, and the messages to send."""
        if self._controller_dirty:
            self._controller_dirty = False
            try:
                self.controller = self._make_controller(self.params)
            except ValueError as exc:
                self.statustext(f"controller kept: {exc}", WARNING)
        state = self.estimate.state
        phase = self.phase
        command = ground_command(phase, bool(self.commander.airborne))
        if command is not None:
            self._controller_idle = True  # on the ground: no controller flies (nor winds up)
        else:
            if self._controller_idle:
                self._controller_idle = False
                self.controller.reset()
            command = cut_throttle(phase, self.controller.step(state, self._setpoint))
        for name, n, data in self._tube_log.samples(self.controller.status):
            msg = mav.MAVLink_debug_float_array_message(int(state.time_s * 1e6), name.encode(), n, data)
            self._outbox.append(Out(RECORD_LINK, None, msg))
        if self.terminated:
            command = TERMINATED_OUTPUT
        self.actuators = command
        if self._armed_at_s is None:
            self._armed_at_s = state.time_s
        if self.camera.step(state.north_m, state.east_m):
            for msg in shot_messages(self.estimate, self.camera.shots - 1):
                self.send(msg)
        text = self._qp_report.text(self.controller.status)
        if text:
            self.statustext(text, WARNING)
        if self._figures_report.due(state.time_s, self.mission_complete):
            self._send_figures()
        answer = actuator_msg(command, self._pending_usec, self.base_mode())
        self._pending_usec = None
        return answer, self._drain()

    def _send_figures(self) -> None:
        """The controller's figures: NAMED_VALUE_FLOAT each, and one status text at mission end."""
        status = self.controller.status
        boot_ms = int(self.time_s * 1e3)
        for name, value in named_values(status):
            self.send(mav.MAVLink_named_value_float_message(boot_ms, name.encode("ascii"), value))
        if self.mission_complete:
            self.statustext(status_text(status), INFO)

    def _guide(self) -> None:
        if self.estimate is not None:  # a breach's response switches mode before this step is flown
            mode, s = self.commander.mode, self.estimate.state
            final = self.phase in FINAL_LANDING_PHASES
            homing = mode == Mode.RTL and self.navigator.modes[Mode.RTL].battery_low
            armed = self.commander.armed
            self.apply_fence(self.fence.step(self.params, self.frame, s, armed, mode, final, homing))
        step = self.navigator.step(self.commander.mode, self.estimate)
        self._nav_step(step)
        if step.target is not None:
            self.navigator.target = step.target
        if self.navigator.target is None:
            self.switch(Mode.LOITER)
        s = self.estimate.state
        target = self.navigator.target
        airspeed = self.navigator.airspeed_mps
        speed = math.hypot(s.velocity_ned_mps[0], s.velocity_ned_mps[1])
        wind = self.estimate.wind_ned
        p, phased = self.params, phase_of(target) is not None
        if not phased:  # the ground-speed floor; a take-off or landing flies its own airspeed
            # along the last course reference, so the guidance below plans with the airspeed flown
            # (with the cruise airspeed in a head wind near it, its bearing feasibility turned the
            # course downwind, which dropped the floor and let a gust blow the aircraft back)
            along = s.course_rad if self._course_ref is None else self._course_ref
            airspeed = airspeed_for_ground_speed(
                airspeed, along, (wind[0], wind[1]), p["GUID_GSPD_MIN"], p["AIRSPEED_MAX"]
            )
        g = self.guidance.follow(
            target.path, (s.north_m, s.east_m), speed, s.course_rad, (wind[0], wind[1]), airspeed
        )
        self._course_ref = g.course_rad
        wanted = Setpoint(airspeed, target.alt_m, g.course_rad, g.roll_ff_rad, g.roll_limit_rad)
        if phased:  # a take-off or landing: below the floor, near the stall
            self._setpoint, texts = phase_setpoint(target, wanted, math.radians(p["ENV_ROLL_MAX"])), []
            self.envelope.reset()
        else:
            self._setpoint, texts = self.envelope.protect(s, wanted, Limits.from_params(p))
        for text in texts:
            self.statustext(text, WARNING)
        self.nav = tm.NavStatus(
            g.roll_ff_rad,
            0.0,
            g.course_rad,
            g.target_bearing_rad,
            g.dist_to_target_m,
            target.alt_m - s.altitude_m,
            airspeed - s.airspeed_mps,
            g.xtrack_m,
        )

    # ================================================================ timers and telemetry
    def poll(self, wall_s: float) -> list[Out]:
        """Failsafes, mission re-requests and due telemetry, at the shell's wall time ``wall_s``."""
        for reply in self.mission.poll(wall_s):
            self._outbox.append(Out(reply.partner[0], reply.partner[1], reply.msg))
        for partner, reply in self.logproto.poll():
            self._outbox.append(Out(partner[0], partner[1], reply))
        if not self.commander.armed:
            self._armed_at_s = None
        action = self.commander.check_gcs(
            wall_s,
            self.params["FS_GCS_ENABL"] == 1,
            self.params["FS_GCS_TIMEOUT"],
            int(self.params["FS_GCS_ACTION"]),
        )
        if action is not None:
            self.statustext(f"failsafe: GCS heartbeat lost, {action.name}", WARNING)
            self.switch(action)
        self._stream([link for link in self.streams if link != RECORD_LINK], wall_s)
        return self._drain()

    def check_plant(self, wall_s: float) -> tuple[PlantVerdict | None, list[Out]]:
        """The plant-silence failsafe (on a connected plant link); NOT_A_PLANT: close the link."""
        if not self._plant_connected:
            return None, []
        verdict = self.commander.check_plant(
            wall_s, self.params["FS_SIM_TIMEOUT"], self._pending_usec is None
        )
        if verdict is PlantVerdict.LOST:
            self.set_plant(False)
        elif verdict is PlantVerdict.NOT_A_PLANT:
            self._plant_connected = False
        return verdict, self._drain()

    def poll_streams(self, links: list[int], wall_s: float) -> list[Out]:
        """Due telemetry of ``links`` (the recording link has no wall-clock cap)."""
        self._stream(links, wall_s)
        return self._drain()

    def _stream(self, links: list[int], wall_s: float) -> None:
        snap = None
        cap = self.params["SR_WALL_MAX"]
        for link in links:
            streams = self.streams.get(link)
            if streams is None:
                continue
            for msg_id in streams.due(self.time_s, wall_s, 0.0 if link == RECORD_LINK else cap):
                snap = snap or self.snapshot(wall_s)
                built = tm.build(msg_id, snap)
                if built is not None:
                    self._outbox.append(Out(link, None, built))

    def heartbeat(self):
        """A HEARTBEAT now (the plant link's too)."""
        return tm.build(tm.HEARTBEAT, self.snapshot())

    def base_mode(self) -> int:
        """HEARTBEAT base_mode flags now (also the HIL_ACTUATOR_CONTROLS mode field)."""
        return tm.mode_flags(self.commander.mode, self.commander.armed, hil=True)

    def mission_state(self) -> tuple[int, int]:
        """(MISSION_STATE, mission_mode) for MISSION_CURRENT."""
        return self.navigator.mission_state(self.commander.mode, bool(self.store.items))

    @property
    def mission_complete(self) -> bool:
        return self.mission_state()[0] == mav.MISSION_STATE_COMPLETE

    def snapshot(self, wall_s: float = 0.0) -> tm.Snapshot:
        home = (self.frame.lat_deg, self.frame.lon_deg, self.frame.alt_m) if self.frame else None
        state, mode = self.mission_state()
        return tm.Snapshot(
            time_s=self.time_s,
            identity=self.identity,
            mode=self.commander.mode,
            armed=self.commander.armed,
            crashed=self.commander.crashed,
            landed_state=self.commander.landed_state(self.phase, self.estimate is not None),
            estimate=self.estimate,
            home=home,
            gps=self.gps,
            plant_ok=self.commander.plant_ok,
            prearm_ok=not cmdr.prearm_failures(self.health()),
            actuators=self.actuators,
            servo_pwm=dict(self.outputs.pwm),
            nav=self.nav,
            mission_seq=self.navigator.mission.seq,
            mission_total=len(self.store.items),
            mission_state=state,
            mission_mode=mode,
            battery=self.battery.figures(self.params),
            wall_unix_s=self._wall_unix_start + wall_s,
            armed_unix_s=None
            if self._armed_at_s is None or not self.commander.armed
            else self._wall_unix_start + self._armed_at_s,
            fence=self.fence.report(self.params, self.frame),
        )
