"""Software in the loop, in one process: the plant, the autopilot's core and the HIL byte path
between them, with no sockets and no other processes (the paper's SIL); and the replay of a recorded
plant link into the same core.

This is the one place the ground side imports the other packages at run time (for `cropwing
compare`): ``sim.plant`` / ``sim.hil.Lockstep`` (the plant and its pure lockstep core) and the
autopilot's vehicle core, built by the autopilot's composition root (``autopilot.build``) as
``cropwing autopilot`` builds it, fed through the autopilot's own tick assembler. The data
crossing between them are the very HIL_* frames of docs/hil-link.md, encoded and parsed by each
side's own code, so SIL and HIL differ only in the transport and in the board delay HIL may add.

Mission upload, mode and arming go through the core's MAVLink handlers as message objects, in the
order `cropwing fly` sends them (upload, AUTO, arm, all before the first answer), so SIL, HIL and a
replay start the mission on the same tick. Telemetry is clocked by sim time (the core gets sim time
as its wall clock), so the SIL record holds every stream at its full rate.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from gcs.delay import DelayLine
from gcs.mavlink import mavlink

BOARD_PERIOD_S = 0.05
GCS_ADDR = ("sil", 0)
TICK_TYPES = ("HIL_GPS", "BATTERY_STATUS", "HIL_STATE_QUATERNION", "HIL_SENSOR")
SIM_COMPONENT = 51  # docs/hil-link.md: the sim speaks as 1/51, the autopilot as 1/1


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


def _gcs_heartbeat():
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
    )


class CoreDriver:
    """The autopilot's vehicle core, configured like `cropwing autopilot --controller C --seed S
    --set ... [--artifact FILE] [--airframe A]` (``artifact``: a path, or None for the shipped design of
    ``airframe``; a ``.toml`` airframe path has none and flies the default design), with the
    mission uploaded, AUTO set and armed the way `cropwing fly` does it.

    Feed it the plant's tick bytes with :meth:`tick`; it returns the HIL_ACTUATOR_CONTROLS the
    autopilot answers (after the first tick, which :meth:`start` takes). ``messages`` collects the
    vehicle's telemetry and the GCS side as received MAVLink messages.
    """

    def __init__(
        self,
        items: list,
        controller: str = "trmpc",
        seed: int = 1,
        sets: dict | None = None,
        artifact: str | Path | None = None,
        airframe: str = "mh850",
    ):
        from autopilot.build import VehicleConfig, build_vehicle
        from autopilot.mavlink.plant import TickAssembler

        config = VehicleConfig(
            controller=controller,
            artifact=Path(artifact) if artifact is not None else None,
            seed=seed,
            sets=dict(sets or {}),
            **({} if airframe.endswith(".toml") else {"airframe": airframe}),
        )
        self.vehicle = build_vehicle(config)
        self.items = list(items)
        self.ticks = TickAssembler()
        self.gcs, self.ap = _Wire(255, 190), _Wire(1, 1)
        self.messages: list = []
        self.truth = None
        self.usec = None
        self._next_heartbeat = 1.0

    def _collect(self, outs) -> None:
        for out in outs:
            msg = self.ap.through(out.msg)
            if msg is not None:
                self.messages.append(msg)

    def _from_gcs(self, msg, now: float) -> None:
        parsed = self.gcs.through(msg)
        self.messages.append(parsed)
        self._collect(self.vehicle.handle(0, GCS_ADDR, parsed, now))

    def _observe(self, data: bytes) -> bool:
        """Take tick bytes as the autopilot's plant link does; True when a tick closed."""
        ticks = self.ticks.feed(data)
        self._collect(self.vehicle.plant_heard(len(ticks), 0.0))  # no plant-silence check here
        for tick in ticks[:1]:  # the plant sends one tick per answer
            self.truth, self.usec = tick.truth, tick.time_usec
            self._collect(self.vehicle.observe(tick))
            return True
        return False

    def start(self, first_tick: bytes) -> None:
        """The plant link comes up (as the autopilot's loop reports it), tick 0 arrives, then the
        GCS's upload, AUTO and arm."""
        if not self._observe(first_tick):
            raise RuntimeError("the first tick has no HIL_SENSOR")
        self._from_gcs(_gcs_heartbeat(), 0.0)
        items = self._upload_list()
        self._from_gcs(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0), 0.0)
        for seq, it in enumerate(items):
            self._from_gcs(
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
        self._from_gcs(
            mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 10, 0, 0, 0, 0, 0),
            0.0,
        )
        self._from_gcs(
            mavlink.MAVLink_command_long_message(
                1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            ),
            0.0,
        )

    def _upload_list(self) -> list:
        """The mission as `cropwing fly` uploads it to this vehicle's autopilot: under ArduPilot home
        (from the HOME_POSITION the first tick gave) at seq 0 (gcs.planning.formats.for_autopilot)."""
        from autopilot.modes import AUTOPILOT_ID
        from gcs.planning.formats import for_autopilot

        home = next(m for m in reversed(self.messages) if m.get_type() == "HOME_POSITION")
        where = (home.latitude * 1e-7, home.longitude * 1e-7, home.altitude * 1e-3)
        return for_autopilot(self.items, where, AUTOPILOT_ID[self.vehicle.identity])

    def answer(self):
        """The autopilot's HIL_ACTUATOR_CONTROLS for the tick last observed."""
        now = self.usec * 1e-6
        if now >= self._next_heartbeat:
            self._from_gcs(_gcs_heartbeat(), now)
            self._next_heartbeat += 1.0
        self.vehicle.guide()
        answer, outs = self.vehicle.actuate()
        self._collect(outs)
        return answer

    def next_tick(self, data: bytes) -> bool:
        """Observe the next tick's bytes (True when a tick closed) and run the telemetry timers."""
        closed = self._observe(data)
        if closed:
            self._collect(self.vehicle.poll(self.usec * 1e-6))
        return closed

    @property
    def mission_complete(self) -> bool:
        return self.vehicle.mission_complete


@dataclass
class SilResult:
    """Ground truth per board tick as the autopilot received it in HIL_STATE_QUATERNION (time_usec;
    lat/lon deg from the 1e7 integers; alt m AMSL from mm; roll rad from the attitude quaternion), the
    vehicle's telemetry as received MAVLink messages (for :func:`gcs.report.telemetry.extract`), and
    whether the mission completed."""

    t_usec: list[int] = field(default_factory=list)
    lat: list[float] = field(default_factory=list)
    lon: list[float] = field(default_factory=list)
    alt: list[float] = field(default_factory=list)
    roll: list[float] = field(default_factory=list)
    messages: list = field(default_factory=list)
    complete: bool = False
    crash: object | None = None  # the plant's sim.plant.Crash record, when the flight ended in one
    touchdowns: list = field(default_factory=list)  # the plant's sim.plant.Touchdown records (landings)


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
    artifact: str | Path | None = None,
    max_sim_s: float = 900.0,
    on_tick: Callable[[float], None] | None = None,
    home: tuple[float, float, float] | None = None,
    start: str = "air",
    battery_mah: float | None = None,
    until: Callable[[list], bool] | None = None,
) -> SilResult:
    """Fly ``items`` (objects with MISSION_ITEM_INT fields) in-process until the mission completes, the
    plant crashes, or ``max_sim_s`` of sim time pass. ``delay_ticks`` holds each actuator command back
    that many board ticks (the same :class:`~gcs.delay.DelayLine` the HIL delay proxy uses).
    ``artifact``: a design artifact file the autopilot core flies instead of the shipped one. ``home``:
    (lat deg, lon deg, ground alt m AMSL) where the plant starts (None: the sim's default home);
    ``start``: "air" (airborne over home) or "ground" (at rest at home, sim.plant.PlantConfig);
    ``battery_mah``: the pack's capacity instead of the airframe's (its BATTERY_STATUS rides the
    same tick bytes as in HIL, docs/hil-link.md); ``until(messages)``: the flight also ends once it is
    true of the telemetry so far (checked every tick)."""
    from autopilot.estimator import quat_to_euler
    from sim.airframe import load_airframe
    from sim.hil import Lockstep
    from sim.plant import Plant, PlantConfig

    where = {} if home is None else {"home": home}
    config = PlantConfig(
        seed=seed,
        wind_ned=wind,
        turbulence=turbulence,
        disturbance=disturbance,
        spread=spread,
        start=start,
        battery_mah=battery_mah,
        **where,
    )
    plant = Plant(load_airframe(airframe), config)
    lockstep = Lockstep(plant, BOARD_PERIOD_S)
    driver = CoreDriver(items, controller, seed, sets, artifact, airframe)
    lockstep.feed(driver.ap.bytes(mavlink.MAVLink_heartbeat_message(1, 3, 0, 0, 3, 3)))
    driver.start(lockstep.make_tick())
    line = DelayLine(delay_ticks)
    result = SilResult(messages=driver.messages)
    while True:
        now = driver.usec * 1e-6
        result.t_usec.append(int(driver.usec))
        result.lat.append(driver.truth.lat_deg)
        result.lon.append(driver.truth.lon_deg)
        result.alt.append(driver.truth.alt_amsl_m)
        result.roll.append(quat_to_euler(driver.truth.q)[0])
        if on_tick:
            on_tick(now)
        ended = until is not None and until(result.messages)
        if driver.mission_complete or plant.crash is not None or now >= max_sim_s or ended:
            result.complete = driver.mission_complete
            result.crash = plant.crash
            result.touchdowns = list(plant.touchdowns)
            return result
        answer = driver.answer()
        answer.controls = line.push(list(answer.controls))
        if not lockstep.feed(driver.ap.bytes(answer)):
            raise RuntimeError(f"the plant did not take the actuator answer at t = {now:.2f} s")
        driver.next_tick(lockstep.make_tick())


@dataclass
class ReplayCheck:
    """Ticks replayed, and the first tick (time_usec) whose answer differs from the recording."""

    ticks: int
    first_mismatch_usec: int | None
    recorded: tuple | None = None
    replayed: tuple | None = None


def recorded_plant_link(messages: Iterable) -> tuple[list[bytes], dict[int, tuple]]:
    """From a plant-link tlog's messages: each tick's bytes (sim -> autopilot, in order, a re-sent
    tick once) and the autopilot's first answer per tick, time_usec -> (controls, mode, flags)."""
    ticks: list[bytes] = []
    seen: set[int] = set()
    current: list[bytes] = []
    answers: dict[int, tuple] = {}
    for msg in messages:
        kind = msg.get_type()
        if msg.get_srcComponent() == SIM_COMPONENT and kind in TICK_TYPES:
            current.append(bytes(msg.get_msgbuf()))
            if kind == "HIL_SENSOR":
                if msg.time_usec not in seen:
                    seen.add(msg.time_usec)
                    ticks.append(b"".join(current))
                current = []
        elif kind == "HIL_ACTUATOR_CONTROLS" and msg.time_usec not in answers:
            answers[msg.time_usec] = (tuple(msg.controls), msg.mode, msg.flags)
    return ticks, answers


def replay_plant_link(
    plant_tlog: str | Path, items: list, controller: str = "trmpc", seed: int = 1, sets: dict | None = None
) -> ReplayCheck:
    """Feed a recorded plant link's ticks into a fresh core and compare every answer with the
    recorded one, bit for bit (the float32 controls as they travel, mode and flags)."""
    from gcs.tlog import read_tlog

    ticks, answers = recorded_plant_link(read_tlog(plant_tlog))
    if not ticks:
        raise ValueError(f"{plant_tlog}: no plant ticks recorded")
    driver = CoreDriver(items, controller, seed, sets)
    driver.start(ticks[0])
    count = 0
    for data in ticks[1:] + [b""]:
        if driver.usec not in answers:
            break
        got = driver.ap.through(driver.answer())
        replayed = (tuple(got.controls), got.mode, got.flags)
        count += 1
        if replayed != answers[driver.usec]:
            return ReplayCheck(count, driver.usec, answers[driver.usec], replayed)
        if not data or not driver.next_tick(data):
            break
    return ReplayCheck(count, None)
