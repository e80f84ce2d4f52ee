"""Software in the loop, in one process: the plant, the autopilot's core and the HIL byte path
between them, with no sockets and no other processes (the paper's SIL).

This is the one place the ground side imports the other packages at run time (DESIGN.md section 1
allows it for `cropwing compare`): ``sim.plant`` / ``sim.hil.Lockstep`` (the plant and its pure
lockstep core) and the autopilot's pure vehicle core (``autopilot.vehicle.Vehicle``, built as
``cropwing autopilot`` builds it). The data crossing between them are the very HIL_* frames of
docs/hil-link.md, encoded and parsed by each side's own code, so SIL and HIL differ only in the
transport and in the board delay HIL adds.

Mission upload, mode and arming go through the core's MAVLink handlers as message objects, in the
order `cropwing fly` sends them (upload, AUTO, arm), so both runs start the mission on the same tick.
Telemetry is clocked by sim time (the core gets sim time as its wall clock), so the SIL record holds
every stream at its full rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from gcs.delay import DelayLine
from gcs.mavlink import mavlink

BOARD_PERIOD_S = 0.05
GCS_ADDR = ("sil", 0)


@dataclass
class SilResult:
    """Ground truth per board tick as the autopilot received it in HIL_STATE_QUATERNION (time_usec;
    lat/lon deg from the 1e7 integers; alt m AMSL from mm), the vehicle's telemetry as received MAVLink
    messages (for :func:`gcs.report.telemetry.extract`), and whether the mission completed."""

    t_usec: list[int] = field(default_factory=list)
    lat: list[float] = field(default_factory=list)
    lon: list[float] = field(default_factory=list)
    alt: list[float] = field(default_factory=list)
    messages: list = field(default_factory=list)
    complete: bool = False


def _make_vehicle(controller: str, seed: int, sets: dict[str, float]):
    from autopilot.cli import _controller_factory, _pid_defaults
    from autopilot.estimator import TruthEstimator
    from autopilot.mission.store import MissionStore
    from autopilot.modes import Identity
    from autopilot.params import Params, pid_specs
    from autopilot.vehicle import Vehicle

    params = Params(pid_specs(_pid_defaults()))
    params.set("CTRL_TYPE", ("trmpc", "pid", "lqr").index(controller))
    for name, value in sets.items():
        params.set(name, value)
    estimator = TruthEstimator(
        seed,
        params["EST_NOISE_POS"],
        params["EST_NOISE_VEL"],
        math.radians(params["EST_NOISE_ATT"]),
        params["EST_WIND_TAU"],
    )
    return Vehicle(params, MissionStore(None), Identity("ardupilot"), _controller_factory(), estimator, [0])


class _Wire:
    """Packs messages as one system would and parses them back, as a receiver sees them."""

    def __init__(self, system: int, component: int):
        self._enc = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
        self._dec = mavlink.MAVLink(None)

    def bytes(self, msg) -> bytes:
        return bytes(msg.pack(self._enc))

    def through(self, msg):
        out = self._dec.parse_buffer(self.bytes(msg)) or []
        return out[0] if out else None


def run_sil(
    items: list,
    *,
    seed: int = 1,
    controller: str = "trmpc",
    sets: dict[str, float] | None = None,
    airframe: str = "mh850",
    disturbance: str = "paper",
    spread: float = 0.1,
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0),
    turbulence: str = "none",
    delay_ticks: int = 0,
    max_sim_s: float = 900.0,
    on_tick: Callable[[float], None] | None = None,
) -> SilResult:
    """Fly ``items`` (objects with MISSION_ITEM_INT fields) in-process until the mission completes or
    ``max_sim_s`` of sim time pass. ``delay_ticks`` holds each actuator command back that many board
    ticks (the same :class:`~gcs.delay.DelayLine` the HIL delay proxy uses)."""
    from autopilot.hil import (
        MSG_HIL_GPS,
        MSG_HIL_SENSOR,
        MSG_HIL_STATE_QUATERNION,
        _new_reader,
        actuator_msg,
        truth_from_fields,
    )
    from sim.airframe import load_airframe
    from sim.hil import Lockstep
    from sim.plant import Plant, PlantConfig

    plant = Plant(
        load_airframe(airframe),
        PlantConfig(seed=seed, wind_ned=wind, turbulence=turbulence, disturbance=disturbance, spread=spread),
    )
    core = Lockstep(plant, BOARD_PERIOD_S)
    reader = _new_reader()
    vehicle = _make_vehicle(controller, seed, sets or {})
    gcs, ap = _Wire(255, 190), _Wire(1, 1)
    result = SilResult()
    line = DelayLine(delay_ticks)

    def collect(outs) -> None:
        for out in outs:
            msg = ap.through(out.msg)
            if msg is not None:
                result.messages.append(msg)

    def from_gcs(msg, now: float) -> None:
        parsed = gcs.through(msg)
        result.messages.append(parsed)
        collect(vehicle.handle(0, GCS_ADDR, parsed, now))

    core.feed(ap.bytes(mavlink.MAVLink_heartbeat_message(1, 3, 0, 0, 3, 3)))

    def tick():
        """Parse one tick's frames as the autopilot's plant link does: (time_usec, truth, gps)."""
        truth = gps = None
        for msgid, f, _raw in reader.feed(core.make_tick()):
            if msgid == MSG_HIL_STATE_QUATERNION:
                truth = truth_from_fields(f)
            elif msgid == MSG_HIL_GPS:
                gps = (f[11], f[4], f[5], f[12])  # fix_type, eph, epv, satellites (autopilot/hil.py)
            elif msgid == MSG_HIL_SENSOR and f[15] == 0:
                return f[0], truth, gps
        raise RuntimeError("the plant's tick had no HIL_SENSOR")

    usec, truth_fields, gps = tick()
    collect(vehicle.observe(truth_fields, gps))
    from_gcs(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 0.0)
    from_gcs(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0), 0.0)
    for seq, it in enumerate(items):
        from_gcs(
            mavlink.MAVLink_mission_item_int_message(
                1,
                1,
                seq,
                int(it.frame),
                int(it.command),
                int(seq == 0),
                int(it.autocontinue),
                float(it.param1),
                float(it.param2),
                float(it.param3),
                float(it.param4),
                int(it.x),
                int(it.y),
                float(it.z),
                0,
            ),
            0.0,
        )
    from_gcs(
        mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 10, 0, 0, 0, 0, 0), 0.0
    )
    from_gcs(
        mavlink.MAVLink_command_long_message(
            1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
        ),
        0.0,
    )
    next_gcs_heartbeat = 1.0
    while True:
        now = usec * 1e-6
        result.t_usec.append(int(usec))
        result.lat.append(truth_fields.lat_deg)
        result.lon.append(truth_fields.lon_deg)
        result.alt.append(truth_fields.alt_amsl_m)
        if on_tick:
            on_tick(now)
        state = vehicle.mission_state()
        if state[0] == 5 or now >= max_sim_s:
            result.complete = state[0] == 5
            break
        if now >= next_gcs_heartbeat:
            from_gcs(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), now)
            next_gcs_heartbeat += 1.0
        vehicle.guide()
        command, outs = vehicle.actuate()
        collect(outs)
        answer = actuator_msg(command, usec, vehicle.base_mode())
        answer.controls = line.push(list(answer.controls))
        if not core.feed(ap.bytes(answer)):
            raise RuntimeError(f"the plant did not take the actuator answer at t = {now:.2f} s")
        usec, truth_fields, gps = tick()
        collect(vehicle.observe(truth_fields, gps))
        collect(vehicle.poll(now))
    return result
