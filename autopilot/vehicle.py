"""The vehicle core: commander, mission, navigator, guidance and control composed, with no I/O.

The I/O shell (autopilot/loop.py) feeds it decoded MAVLink messages with their sender, plant ticks
and the two clocks, and sends what it returns. Each outbound message is an :class:`Out`: to one
partner (the request's sender), to every peer of one link, or to every link. The wall clock is
passed in, never read, so the core runs identically in a unit test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mav

from autopilot import commander as cmdr
from autopilot import telemetry as tm
from autopilot.camera import DistanceTrigger
from autopilot.commander import Commander, Health
from autopilot.control.api import ActuatorCommand, Controller, Setpoint
from autopilot.estimator import Estimate, Estimator, TruthSample
from autopilot.geo import LocalFrame
from autopilot.guidance import GuidanceGains, Line, Orbit, follow_line, follow_orbit
from autopilot.mission import items as mi
from autopilot.mission.store import MissionStore
from autopilot.mission.transfer import MissionProtocol
from autopilot.modes import Identity, Mode, decode_custom_mode, decode_do_set_mode
from autopilot.navigator import Navigator, NavItem
from autopilot.paramproto import ParamProtocol
from autopilot.params import CONTROL_PARAMS, Params

RECORD_LINK = -1  # the tlog: a link without a socket and without a wall-clock rate cap
BOARD_PERIOD_S = 0.05
MAV_SEVERITY_WARNING, MAV_SEVERITY_NOTICE, MAV_SEVERITY_INFO = 4, 5, 6
HOLD_DISTANCE_M = 10_000.0  # a course hold is a line this long ahead of where it began


@dataclass(frozen=True, slots=True)
class Out:
    """An outbound message. link None: every link; addr None: every peer of ``link``."""

    link: int | None
    addr: object | None
    msg: object


class Vehicle:
    """One MAVLink vehicle. ``make_controller(params) -> Controller`` rebuilds the controller when a
    control parameter changes; ``save_params()`` persists after a successful PARAM_SET."""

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
        self.navigator = Navigator()
        self.camera = DistanceTrigger()
        self.camera.set_distance(params["CAM_TRIGG_DIST"])
        self.streams = {link: tm.StreamSet() for link in self.links}
        self._outbox: list[Out] = []
        self.mission = MissionProtocol(store, self._set_current, self._statustext)
        self.paramproto = ParamProtocol(params, identity, self._param_changed, self._statustext)
        self.frame: LocalFrame | None = None
        self.estimate: Estimate | None = None
        self.time_s = 0.0
        self.plant_ok = False
        self.gps = (0, 9999, 9999, 0)
        self.actuators: ActuatorCommand | None = None
        self.nav = tm.NavStatus()
        self._nav_loaded_version = -1
        self._mission_started = False
        self._path: Line | Orbit | None = None
        self._alt_ref = 0.0
        self._speed_override: float | None = None
        self._guided_target: tuple[float, float, float] | None = None  # north, east, alt above home
        self._setpoint: Setpoint | None = None
        self._ticks = 0
        self._armed_time_s = 0.0
        self._qp_fallbacks_reported = 0
        self._controller_dirty = False

    # ================================================================ inbound messages
    def handle(self, link: int, addr, msg, wall_s: float) -> list[Out]:
        """Answer one message from (link, addr)."""
        kind = msg.get_type()
        target = getattr(msg, "target_system", 0)
        if target not in (0, 1) and kind not in ("HEARTBEAT",):
            return self._drain()
        if kind == "HEARTBEAT":
            if msg.type == 6 or msg.autopilot == 8:  # a GCS or an API client
                self.commander.gcs_heartbeat(wall_s)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            if getattr(msg, "target_component", 0) in (0, 1):
                self._command(link, addr, msg, kind == "COMMAND_INT")
        elif kind == "SET_MODE":
            mode = decode_custom_mode(msg.custom_mode, self.identity) if msg.base_mode & 1 else None
            if mode is None:
                self._statustext(f"SET_MODE: custom_mode {msg.custom_mode} is not a mode")
            else:
                self._request_mode(mode)
        elif kind.startswith("MISSION_"):
            partner = (link, addr)
            src = (msg.get_srcSystem(), msg.get_srcComponent())
            for reply in self.mission.handle(msg, partner, src[0], src[1], wall_s):
                self._outbox.append(Out(reply.partner[0], reply.partner[1], reply.msg))
            self._sync_mission()
            if kind == "MISSION_SET_CURRENT":
                self._send_mission_current()
        elif kind.startswith("PARAM_"):
            for reply in self.paramproto.handle(msg):
                # a set value goes to everyone, so every GCS stays in step
                dest = (None, None) if kind == "PARAM_SET" else (link, addr)
                self._outbox.append(Out(dest[0], dest[1], reply))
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
        out, self._outbox = self._outbox, []
        return out

    def _statustext(self, text: str, severity: int = MAV_SEVERITY_NOTICE) -> None:
        self._outbox.append(
            Out(None, None, mav.MAVLink_statustext_message(severity, text.encode("ascii", "replace")[:50]))
        )

    # ================================================================ commands
    def _ack(self, link, addr, msg, command: int, result: int) -> None:
        self._outbox.append(
            Out(
                link,
                addr,
                mav.MAVLink_command_ack_message(
                    command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
                ),
            )
        )

    def _command(self, link, addr, msg, is_int: bool) -> None:
        c = msg.command
        p = (msg.param1, msg.param2, msg.param3, msg.param4)
        if is_int:
            lat, lon, z = msg.x * 1e-7, msg.y * 1e-7, msg.z
        else:
            lat, lon, z = msg.param5, msg.param6, msg.param7
        handler = _COMMANDS.get(c)
        if handler is None:
            self._ack(link, addr, msg, c, cmdr.UNSUPPORTED)
            return
        result = handler(self, link, addr, msg, p, lat, lon, z, is_int)
        self._ack(link, addr, msg, c, result)
        if (
            c
            in (
                mav.MAV_CMD_REQUEST_MESSAGE,
                mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                mav.MAV_CMD_GET_HOME_POSITION,
            )
            and result == cmdr.ACCEPTED
        ):
            msg_id = (
                tm.AUTOPILOT_VERSION
                if c == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
                else (tm.HOME_POSITION if c == mav.MAV_CMD_GET_HOME_POSITION else int(p[0]))
            )
            built = tm.build(msg_id, self.snapshot())
            if built is not None:
                self._outbox.append(Out(link, addr, built))

    def _cmd_arm(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        force = p[1] == 21196
        if p[0] == 1:
            result, text = self.commander.arm(self.health(), force)
        elif p[0] == 0:
            result, text = self.commander.disarm()
        else:
            self._statustext(f"ARM_DISARM: param1 {p[0]!r} is not 0 or 1")
            return cmdr.DENIED
        if text:
            self._statustext(text, MAV_SEVERITY_WARNING if result else MAV_SEVERITY_INFO)
            if result == cmdr.ACCEPTED:
                self._heartbeat_now()
                if self.commander.armed:
                    # the flight starts now (the plant clock was held while disarmed): anchor the
                    # mode's path at the aircraft's state now, so the flight does not depend on when
                    # the mode was chosen relative to the plant's first tick
                    self._enter_mode(self.commander.mode)
        return result

    def _cmd_set_mode(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        mode = decode_do_set_mode(p[0], p[1], p[2], self.identity)
        if mode is None:
            self._statustext(f"DO_SET_MODE: mode {p[1]!r}/{p[2]!r} is not a mode of this vehicle")
            return cmdr.DENIED
        return self._request_mode(mode)

    def _cmd_mission_start(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if not self.store.items:
            self._statustext("MISSION_START: no mission")
            return cmdr.DENIED
        first = int(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None
        if first is not None and first >= len(self.store.items):
            self._statustext(f"MISSION_START: first item {first} beyond the mission")
            return cmdr.DENIED
        if self.commander.mode is Mode.AUTO and first is None:
            return cmdr.ACCEPTED  # already flying it: a retry or MAVSDK's second step
        if first is not None:
            self._set_current(first)
        return self._request_mode(Mode.AUTO)

    def _cmd_rtl(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        return self._request_mode(Mode.RTL)

    def _cmd_takeoff(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if math.isfinite(z) and z > 0:
            try:
                self.params.set("TKOFF_ALT", z)
            except ValueError as exc:
                self._statustext(f"NAV_TAKEOFF: {exc}")
                return cmdr.DENIED
        return self._request_mode(Mode.TAKEOFF)

    def _cmd_land(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        self._statustext("NAV_LAND: no landing in this airborne SITL; use RTL")
        return cmdr.DENIED

    def _cmd_change_speed(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        speed = p[1]
        if not math.isfinite(speed) or speed == -1:
            return cmdr.ACCEPTED
        lo, hi = self.params["AIRSPEED_MIN"], self.params["AIRSPEED_MAX"]
        if not lo <= speed <= hi:
            self._statustext(f"DO_CHANGE_SPEED: {speed:g} m/s outside [{lo:g}, {hi:g}]")
            return cmdr.DENIED
        self._speed_override = speed
        return cmdr.ACCEPTED

    def _cmd_cam_trigg_dist(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if not math.isfinite(p[0]) or p[0] < 0:
            self._statustext(f"DO_SET_CAM_TRIGG_DIST: distance {p[0]!r} invalid")
            return cmdr.DENIED
        self.camera.set_distance(p[0])
        if p[2] == 1:
            self.camera.trigger_once()
        return cmdr.ACCEPTED

    def _cmd_reposition(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if self.frame is None:
            return cmdr.TEMPORARILY_REJECTED
        if not (math.isfinite(lat) and math.isfinite(lon)) or (lat == 0 and lon == 0):
            self._statustext(f"DO_REPOSITION: position {lat!r},{lon!r} invalid")
            return cmdr.DENIED
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            self._statustext(f"DO_REPOSITION: position {lat:g},{lon:g} out of range")
            return cmdr.DENIED
        frame = msg.frame if is_int else 0
        if not math.isfinite(z):
            alt = self.estimate.state.altitude_m if self.estimate else self.params["RTL_ALT"]
        elif frame in mi.FRAME_RELATIVE or frame in mi.FRAME_TERRAIN:
            alt = z
        else:
            alt = z - self.frame.alt_m
        n, e, _ = self.frame.to_ned(lat, lon, self.frame.alt_m)
        self._guided_target = (n, e, alt)
        if self.commander.mode is Mode.GUIDED:
            self._enter_mode(Mode.GUIDED)
            return cmdr.ACCEPTED
        return self._request_mode(Mode.GUIDED)

    def _cmd_interval(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if not math.isfinite(p[0]) or not math.isfinite(p[1]):
            return cmdr.DENIED
        if link not in self.streams:
            return cmdr.DENIED
        return cmdr.ACCEPTED if self.streams[link].set_interval(int(p[0]), p[1]) else cmdr.UNSUPPORTED

    def _cmd_request_message(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if not math.isfinite(p[0]) or int(p[0]) not in tm.BUILDABLE:
            return cmdr.UNSUPPORTED
        if int(p[0]) == tm.HOME_POSITION and self.frame is None:
            return cmdr.TEMPORARILY_REJECTED
        return cmdr.ACCEPTED

    def _cmd_capabilities(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        return cmdr.ACCEPTED

    def _cmd_home(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        return cmdr.ACCEPTED if self.frame is not None else cmdr.TEMPORARILY_REJECTED

    def _cmd_set_home(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        if p[0] == 1:
            if self.estimate is None:
                return cmdr.TEMPORARILY_REJECTED
            lat, lon = self.estimate.lat_deg, self.estimate.lon_deg
            z = self.estimate.alt_amsl_m - self.estimate.state.altitude_m if self.frame else z
        elif not (
            math.isfinite(lat)
            and math.isfinite(lon)
            and math.isfinite(z)
            and -90 <= lat <= 90
            and -180 <= lon <= 180
        ):
            self._statustext(f"DO_SET_HOME: position {lat!r},{lon!r},{z!r} invalid")
            return cmdr.DENIED
        self.frame = LocalFrame(lat, lon, z)
        self._nav_loaded_version = -1
        self._sync_mission()
        self._outbox.append(Out(None, None, tm.build(tm.HOME_POSITION, self.snapshot())))
        return cmdr.ACCEPTED

    def _cmd_set_mission_current(self, link, addr, msg, p, lat, lon, z, is_int) -> int:
        seq = p[0]
        if not math.isfinite(seq) or not 0 <= seq < max(len(self.store.items), 1):
            self._statustext(f"DO_SET_MISSION_CURRENT: seq {seq!r} is not an item")
            return cmdr.DENIED
        self._set_current(int(seq))
        self._send_mission_current()
        return cmdr.ACCEPTED

    # ================================================================ modes
    def health(self) -> Health:
        return Health(self.plant_ok, self.estimate is not None, self.frame is not None)

    def _request_mode(self, mode: Mode) -> int:
        if mode is Mode.AUTO and not self.store.items:
            self._statustext("AUTO: no mission")
            return cmdr.DENIED
        if mode is not self.commander.mode or mode is Mode.AUTO and self.navigator.complete:
            self._enter_mode(mode)
        return cmdr.ACCEPTED

    def _enter_mode(self, mode: Mode) -> None:
        changed = self.commander.set_mode(mode)
        est = self.estimate
        here = (est.state.north_m, est.state.east_m) if est else (0.0, 0.0)
        alt = est.state.altitude_m if est else self.params["RTL_ALT"]
        course = est.state.course_rad if est else 0.0
        radius = self.params["WP_LOITER_RAD"]
        self._setpoint = None
        if mode is Mode.AUTO:
            self._sync_mission()
            start = None
            if not self._mission_started or self.navigator.complete:
                start = self._first_seq()
            events = self.navigator.start(start, here[0], here[1], alt)
            self._mission_started = True
            self._nav_events(events)
            self._path = None
        elif mode is Mode.RTL:
            self._path, self._alt_ref = Orbit((0.0, 0.0), radius), self.params["RTL_ALT"]
        elif mode is Mode.LOITER:
            self._path, self._alt_ref = Orbit(here, radius), alt
        elif mode is Mode.GUIDED:
            n, e, a = self._guided_target or (here[0], here[1], alt)
            self._path, self._alt_ref = Orbit((n, e), radius), a
        else:  # MANUAL, FBWA, TAKEOFF: hold the course flown at entry
            ahead = (
                here[0] + HOLD_DISTANCE_M * math.cos(course),
                here[1] + HOLD_DISTANCE_M * math.sin(course),
            )
            self._path = Line(here, ahead)
            self._alt_ref = self.params["TKOFF_ALT"] if mode is Mode.TAKEOFF else alt
        if changed:
            self._statustext(f"mode {mode.name}", MAV_SEVERITY_INFO)
            self._heartbeat_now()
            self._send_mission_current()

    def _first_seq(self) -> int:
        items = self.store.items
        if (
            self.identity is Identity.ARDUPILOT
            and self.params["MIS_SKIP_HOME"] == 1
            and len(items) > 1
            and items[0].command == mi.NAV_WAYPOINT
            and items[0].frame == 0
        ):
            return 1
        return 0

    def _set_current(self, seq: int) -> int:
        self._sync_mission()
        now = self.navigator.set_current(seq)
        self._mission_started = True
        if self.commander.mode is Mode.AUTO and self.estimate is not None:
            s = self.estimate.state
            self._nav_events(self.navigator.start(now, s.north_m, s.east_m, s.altitude_m))
        return now

    def _sync_mission(self) -> None:
        """Load a new mission into the navigator (once home is known to place its items)."""
        if self.store.version == self._nav_loaded_version or self.frame is None:
            return
        self._nav_loaded_version = self.store.version
        self.navigator.load(self._nav_items())
        self._mission_started = False
        if self.commander.mode is Mode.AUTO:
            if self.store.items:
                self._enter_mode(Mode.AUTO)
            else:
                self._enter_mode(Mode.LOITER)
        self._send_mission_current()

    def _nav_items(self) -> list[NavItem]:
        out: list[NavItem] = []
        last = (0.0, 0.0)
        for it in self.store.items:
            if it.command in mi.POSITIONAL and not (it.x == 0 and it.y == 0):
                n, e, _ = self.frame.to_ned(it.lat_deg, it.lon_deg, self.frame.alt_m)
                last = (n, e)
            else:
                n, e = last
            if it.frame in mi.FRAME_GLOBAL:
                alt = it.z - self.frame.alt_m
            elif it.frame in mi.FRAME_RELATIVE or it.frame in mi.FRAME_TERRAIN:
                alt = it.z
            else:
                alt = math.nan
            if it.command in mi.POSITIONAL and it.command != mi.NAV_TAKEOFF and not math.isfinite(alt):
                alt = self.params["RTL_ALT"]
            out.append(NavItem(it, n, e, alt))
        return out

    def _nav_events(self, ev) -> None:
        for seq in ev.reached:
            self._outbox.append(Out(None, None, mav.MAVLink_mission_item_reached_message(seq)))
        if ev.speed_mps is not None:
            lo, hi = self.params["AIRSPEED_MIN"], self.params["AIRSPEED_MAX"]
            self._speed_override = min(max(ev.speed_mps, lo), hi)
        if ev.camera_distance_m is not None:
            self.camera.set_distance(ev.camera_distance_m)
        if ev.trigger_now:
            self.camera.trigger_once()
        for text in ev.messages:
            self._statustext(text, MAV_SEVERITY_WARNING)
        if ev.current_changed or ev.complete:
            self._send_mission_current()
        if ev.complete:
            self._statustext("mission complete", MAV_SEVERITY_INFO)
            self._enter_mode(Mode.RTL if ev.rtl else Mode.LOITER)

    def _send_mission_current(self) -> None:
        self._outbox.append(Out(None, None, tm.build(tm.MISSION_CURRENT, self.snapshot())))

    def _heartbeat_now(self) -> None:
        self._outbox.append(Out(None, None, tm.build(tm.HEARTBEAT, self.snapshot())))

    # ================================================================ parameters
    def _param_changed(self, name: str) -> None:
        if name in CONTROL_PARAMS:
            self._controller_dirty = True
        elif name == "CAM_TRIGG_DIST":
            self.camera.set_distance(self.params[name])
        elif name.startswith("EST_") and hasattr(self.estimator, "pos_sigma_m"):
            self.estimator.pos_sigma_m = self.params["EST_NOISE_POS"]
            self.estimator.vel_sigma_mps = self.params["EST_NOISE_VEL"]
            self.estimator.att_sigma_rad = math.radians(self.params["EST_NOISE_ATT"])
            self.estimator.wind_tau_s = self.params["EST_WIND_TAU"]
        self._save_params()

    # ================================================================ plant ticks
    def set_plant(self, connected: bool) -> list[Out]:
        if connected != self.plant_ok:
            self.plant_ok = connected
            if connected:
                self._statustext("plant link up", MAV_SEVERITY_INFO)
            else:
                self._statustext("plant link lost: holding", MAV_SEVERITY_WARNING)
        return self._drain()

    def observe(self, sample: TruthSample, gps: tuple[int, int, int, int] | None) -> list[Out]:
        """Take one plant tick's truth (and HIL_GPS fix info when the tick carried one)."""
        if gps is not None:
            self.gps = gps
        if self.frame is None:
            agl = self.params["HOME_AGL"]
            self.frame = LocalFrame(sample.lat_deg, sample.lon_deg, sample.alt_amsl_m - agl)
            self._statustext(f"home set, {agl:g} m below the first fix", MAV_SEVERITY_INFO)
            self._sync_mission()
            self._outbox.append(Out(None, None, tm.build(tm.HOME_POSITION, self.snapshot())))
        self.estimate = self.estimator.update(sample, self.frame)
        self.time_s = sample.time_s
        return self._drain()

    def control(self) -> tuple[ActuatorCommand, list[Out]]:
        """One board tick: :meth:`guide` then :meth:`actuate`. Needs observe() first."""
        self.guide()
        return self.actuate()

    def guide(self) -> None:
        """The navigation/guidance half of a board tick (runs every GUID_PERIOD)."""
        every = max(1, int(round(self.params["GUID_PERIOD"] / BOARD_PERIOD_S)))
        if self._setpoint is None or self._ticks % every == 0:
            self._guide()
        self._ticks += 1

    def actuate(self) -> tuple[ActuatorCommand, list[Out]]:
        """The control half of a board tick: the controller on the current setpoint."""
        if self._controller_dirty:
            self._controller_dirty = False
            try:
                self.controller = self._make_controller(self.params)
            except ValueError as exc:
                self._statustext(f"controller kept: {exc}", MAV_SEVERITY_WARNING)
        state = self.estimate.state
        command = self.controller.step(state, self._setpoint)
        self.actuators = command
        self._armed_time_s += BOARD_PERIOD_S
        if self.camera.step(state.north_m, state.east_m):
            self._shot()
        status = self.controller.status
        if status.qp_fallbacks > self._qp_fallbacks_reported:
            if status.qp_fallbacks - self._qp_fallbacks_reported >= 1 and (
                self._qp_fallbacks_reported == 0 or status.qp_fallbacks % 100 == 0
            ):
                self._statustext(
                    f"QP fallback: {status.qp_fallbacks} of {status.qp_solves} solves", MAV_SEVERITY_WARNING
                )
            self._qp_fallbacks_reported = status.qp_fallbacks
        return command, self._drain()

    def _guide(self) -> None:
        s = self.estimate.state
        p = (s.north_m, s.east_m)
        if self.commander.mode is Mode.AUTO:
            target, events = self.navigator.step(
                s.north_m,
                s.east_m,
                s.altitude_m,
                s.course_rad,
                s.time_s,
                self.params["WP_RADIUS"],
                self.params["WP_LOITER_RAD"],
            )
            self._nav_events(events)
            if target is not None:
                self._path, self._alt_ref = target.path, target.alt_m
        elif self.commander.mode is Mode.TAKEOFF and s.altitude_m >= self.params["TKOFF_ALT"] - 3.0:
            self._statustext("takeoff complete", MAV_SEVERITY_INFO)
            self._enter_mode(Mode.LOITER)
        if self._path is None:
            self._enter_mode(Mode.LOITER)
        gains = GuidanceGains(
            math.radians(self.params["GUID_CHI_INF"]),
            self.params["GUID_K_PATH"],
            self.params["GUID_K_ORBIT"],
            self.params["GUID_FF_GAIN"],
            self.params["GUID_LEAD"],
            self.params["GUID_RATE_FF"],
        )
        airspeed = self._speed_override or self.params["AIRSPEED_CRUISE"]
        speed = math.hypot(s.velocity_ned_mps[0], s.velocity_ned_mps[1])
        if isinstance(self._path, Orbit):
            g = follow_orbit(self._path, p, speed, gains, s.course_rad)
        else:
            g = follow_line(self._path, p, gains, speed, s.course_rad)
        self._setpoint = Setpoint(airspeed, self._alt_ref, g.course_rad, g.roll_ff_rad)
        self.nav = tm.NavStatus(
            g.roll_ff_rad,
            0.0,
            g.course_rad,
            g.target_bearing_rad,
            g.dist_to_target_m,
            self._alt_ref - s.altitude_m,
            airspeed - s.airspeed_mps,
            g.xtrack_m,
        )

    def _shot(self) -> None:
        est, index = self.estimate, self.camera.shots - 1
        s = est.state
        t_us = int(s.time_s * 1e6)
        rel = s.altitude_m
        q = _euler_to_quat(s.roll_rad, s.pitch_rad, s.yaw_rad)
        lat, lon = int(round(est.lat_deg * 1e7)), int(round(est.lon_deg * 1e7))
        for msg in (
            mav.MAVLink_camera_trigger_message(t_us, index),
            mav.MAVLink_camera_feedback_message(
                t_us,
                0,
                0,
                index,
                lat,
                lon,
                est.alt_amsl_m,
                rel,
                math.degrees(s.roll_rad),
                math.degrees(s.pitch_rad),
                math.degrees(s.yaw_rad) % 360.0,
                0.0,
                0,
                index + 1,
            ),
            mav.MAVLink_camera_image_captured_message(
                int(s.time_s * 1000),
                0,
                0,
                lat,
                lon,
                int(round(est.alt_amsl_m * 1000)),
                int(round(rel * 1000)),
                q,
                index,
                1,
                b"",
            ),
        ):
            self._outbox.append(Out(None, None, msg))

    # ================================================================ timers and telemetry
    def poll(self, wall_s: float) -> list[Out]:
        """Failsafes, mission re-requests and due telemetry, at the shell's wall time ``wall_s``."""
        for reply in self.mission.poll(wall_s):
            self._outbox.append(Out(reply.partner[0], reply.partner[1], reply.msg))
        action = self.commander.check_gcs(
            wall_s,
            self.params["FS_GCS_ENABL"] == 1,
            self.params["FS_GCS_TIMEOUT"],
            int(self.params["FS_GCS_ACTION"]),
        )
        if action is not None:
            self._statustext(f"failsafe: GCS heartbeat lost, {action.name}", MAV_SEVERITY_WARNING)
            self._enter_mode(action)
        self._stream([link for link in self.streams if link != RECORD_LINK], wall_s)
        return self._drain()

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

    def base_mode(self) -> int:
        """HEARTBEAT base_mode flags now (also the HIL_ACTUATOR_CONTROLS mode field)."""
        return tm.mode_flags(self.commander.mode, self.commander.armed, hil=True)

    def mission_state(self) -> tuple[int, int]:
        """(MISSION_STATE, mission_mode) for MISSION_CURRENT."""
        if not self.store.items:
            return 1, 0
        in_auto = self.commander.mode is Mode.AUTO
        if self.navigator.complete:
            return 5, 1 if in_auto else 0
        if not self._mission_started:
            return 2, 0
        return (3, 1) if in_auto else (4, 2)

    def snapshot(self, wall_s: float = 0.0) -> tm.Snapshot:
        home = (self.frame.lat_deg, self.frame.lon_deg, self.frame.alt_m) if self.frame else None
        state, mode = self.mission_state()
        remaining = max(0.0, 1.0 - self._armed_time_s / self.params["BATT_ENDURANCE"])
        return tm.Snapshot(
            time_s=self.time_s,
            identity=self.identity,
            mode=self.commander.mode,
            armed=self.commander.armed,
            estimate=self.estimate,
            home=home,
            gps=self.gps,
            plant_ok=self.plant_ok,
            prearm_ok=not self._prearm(),
            actuators=self.actuators,
            nav=self.nav,
            mission_seq=self.navigator.seq,
            mission_total=len(self.store.items),
            mission_state=state,
            mission_mode=mode,
            battery_remaining=remaining,
            wall_unix_s=self._wall_unix_start + wall_s,
        )

    def _prearm(self) -> list[str]:
        return cmdr.prearm_failures(self.health())


def _euler_to_quat(roll: float, pitch: float, yaw: float) -> list[float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


_COMMANDS = {
    mav.MAV_CMD_COMPONENT_ARM_DISARM: Vehicle._cmd_arm,
    mav.MAV_CMD_DO_SET_MODE: Vehicle._cmd_set_mode,
    mav.MAV_CMD_MISSION_START: Vehicle._cmd_mission_start,
    mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: Vehicle._cmd_rtl,
    mav.MAV_CMD_NAV_TAKEOFF: Vehicle._cmd_takeoff,
    mav.MAV_CMD_NAV_LAND: Vehicle._cmd_land,
    mav.MAV_CMD_DO_CHANGE_SPEED: Vehicle._cmd_change_speed,
    mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST: Vehicle._cmd_cam_trigg_dist,
    mav.MAV_CMD_DO_REPOSITION: Vehicle._cmd_reposition,
    mav.MAV_CMD_SET_MESSAGE_INTERVAL: Vehicle._cmd_interval,
    mav.MAV_CMD_REQUEST_MESSAGE: Vehicle._cmd_request_message,
    mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: Vehicle._cmd_capabilities,
    mav.MAV_CMD_GET_HOME_POSITION: Vehicle._cmd_home,
    mav.MAV_CMD_DO_SET_HOME: Vehicle._cmd_set_home,
    mav.MAV_CMD_DO_SET_MISSION_CURRENT: Vehicle._cmd_set_mission_current,
}
