"""A flight over MAVLink with real processes: `cropwing sim` and `cropwing autopilot` started as
children on free loopback ports, the mission uploaded, AUTO set, armed, followed to its end.

The ground side records its link to ``flight.tlog`` in the flight's folder; the autopilot records
the plant link to ``plant.tlog`` and its full-rate telemetry to ``vehicle.tlog`` there, and the
children's output goes to ``sim.log`` and ``autopilot.log``. The children end with this process,
also on Ctrl-C or an error (:mod:`gcs.processes`).

The flight ends when the mission completes, on a crash, or when the vehicle has landed and disarmed
short of the end of its mission (a battery failsafe's landing at home, a LAND): at once, with where,
when and why it landed (:class:`gcs.monitor.LandingWatch`), not after the timeout.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from gcs.client import Vehicle, VehicleError
from gcs.client.mission_transfer import TransferFailed
from gcs.delay import DelayProxy, ticks_for
from gcs.monitor import Landing, LandingWatch
from gcs.planning.formats import for_autopilot
from gcs.processes import ChildFailed, Children, cropwing_argv
from gcs.runner.crash import CrashWatch
from gcs.runner.settings import Settings
from mavwire.dialect import mav

#: sim-time budget of a flight: this many times the planned mission time, plus a margin (s)
BUDGET_FACTOR, BUDGET_MARGIN_S = 3.0, 120.0
#: wall seconds a child may take to say it is ready
START_TIMEOUT_S, READY_TIMEOUT_S = 60.0, 90.0
#: wall seconds a landed, disarmed vehicle is given to report its mission COMPLETE (a NAV_LAND's end:
#: the vehicle sends MISSION_CURRENT before it disarms, so this is only a margin for a lost packet)
MISSION_STATE_WAIT_S = 2.0


def budget_s(planned_s: float) -> float:
    """Sim seconds a mission planned to take ``planned_s`` may fly before it counts as not completing."""
    return BUDGET_FACTOR * planned_s + BUDGET_MARGIN_S


def start_of(items: list) -> str:
    """Where the sim starts for a mission: on the ground when it has a NAV_TAKEOFF (it takes off),
    else airborne over home (the paper's flight)."""
    return "ground" if any(it.command == mav.MAV_CMD_NAV_TAKEOFF for it in items) else "air"


def sim_argv(s: Settings, start: str = "air") -> list[str]:
    """`cropwing sim` for ``s``, listening on a free loopback TCP port it prints, starting ``start``
    (air or ground). Values go as ``--opt=value``, so a negative one is not taken for an option."""
    options = {
        "listen": "tcp:127.0.0.1:0",
        "airframe": s.airframe,
        "speed": "max" if s.speed is None else repr(s.speed),
        "seed": str(s.seed),
        "wind": ",".join(repr(w) for w in s.wind),
        "turbulence": s.turbulence,
        "disturbance": s.disturbance,
        "spread": repr(s.spread),
    }
    if s.battery_mah is not None:
        options["battery-mah"] = repr(s.battery_mah)
    if s.home is not None:
        options["home"] = ",".join(repr(v) for v in s.home)
    if start != "air":
        options["start"] = start
    if s.signing_key is not None:
        options["signing-key"] = str(s.signing_key)  # only the signed autopilot steps the plant
    return cropwing_argv("sim", *(f"--{name}={value}" for name, value in options.items()))


def autopilot_argv(s: Settings, sim_port: int, gcs_port: int, out: Path) -> list[str]:
    """`cropwing autopilot` for ``s``: plant link to ``sim_port``, GCS link pushed to ``gcs_port``,
    state and tlogs in ``out``."""
    argv = cropwing_argv(
        "autopilot",
        "--sim",
        f"tcp:127.0.0.1:{sim_port}",
        "--gcs",
        f"udpout:127.0.0.1:{gcs_port}",
        "--api",
        "none",
        "--controller",
        s.controller,
        "--seed",
        str(s.seed),
        "--state-dir",
        str(out / "autopilot-state"),
        "--tlog-plant",
        str(out / "plant.tlog"),
        "--tlog",
        str(out / "vehicle.tlog"),
    )
    if not s.airframe.endswith(".toml"):
        # the autopilot flies the named airframe's design; a custom .toml airframe has none shipped
        argv += ["--airframe", s.airframe]
    for name, value in {**s.choice_params(), **s.params}.items():
        argv += ["--set", f"{name}={value!r}"]
    if s.artifact is not None:
        argv += ["--artifact", str(s.artifact)]
    if s.signing_key is not None:
        argv += ["--signing-key", str(s.signing_key)]
    for url in s.links:
        argv += ["--link", url]
    return argv


@dataclass
class FlightRun:
    """What one flight produced: the GCS link's messages in order, wall time (s), the GCS link's tlog,
    why it failed (None when the mission completed), whether it ended in a crash, and where and when
    it landed (None: it did not come to rest disarmed; set also when the mission ended landing)."""

    messages: list
    wall_s: float
    tlog: Path
    error: str | None = None
    crashed: bool = False
    landing: Landing | None = None


class Crashed(VehicleError):
    """The vehicle reported a crash: the flight is over."""


class LandedShort(VehicleError):
    """The vehicle landed and disarmed before its mission was complete: the flight is over."""


def run_flight(
    s: Settings, items: list, out: Path, console: Console, planned_s: float, label: str = "flying"
) -> FlightRun:
    """Start sim + autopilot, upload ``items``, fly them to completion; children stopped on return.

    A flight that has not completed after :func:`budget_s` of ``planned_s`` seconds of sim time, or
    within ``s.timeout_s`` of wall time, ends with ``error`` set; what was recorded is kept. Ctrl-C
    propagates (after the children are stopped).
    """
    out.mkdir(parents=True, exist_ok=True)
    record: list = []
    tlog = out / "flight.tlog"
    start = time.monotonic()
    error = None
    proxy = None
    vehicle = Vehicle("udpin:127.0.0.1:0", tlog=str(tlog), record=record, signing_key=s.signing_secret)
    watch = CrashWatch()
    vehicle.add_listener(watch.see)
    landings = LandingWatch()
    vehicle.add_listener(landings.see)
    crashed = False
    try:
        with Children() as children:
            sim = children.start("sim", sim_argv(s, start_of(items)), out / "sim.log")
            port = int(sim.wait_for_line(r"listening on tcp:[\d.]+:(\d+)", START_TIMEOUT_S).group(1))
            if s.hil_delay_s > 0:
                proxy = DelayProxy(port, ticks_for(s.hil_delay_s))
                port = proxy.port
            children.start(
                "autopilot", autopilot_argv(s, port, vehicle.local_port, out), out / "autopilot.log"
            )
            vehicle.wait_ready(timeout=READY_TIMEOUT_S)
            landings.autopilot = vehicle.autopilot  # for the mode it lands in
            # under ArduPilot seq 0 is home (never flown): the mission follows from seq 1
            uploaded = for_autopilot(items, vehicle.home_lla, vehicle.autopilot)
            vehicle.upload_mission(uploaded)
            vehicle.set_current(0)
            # AUTO before arming: the lockstep plant waits for an armed autopilot, so the mission
            # starts on the first tick, as in an in-process SIL run (gcs.sil)
            vehicle.set_mode("AUTO")
            vehicle.arm()
            _follow(
                vehicle,
                watch,
                landings,
                children,
                len(uploaded),
                s.timeout_s - (time.monotonic() - start),
                budget_s(planned_s),
                console,
                label,
            )
    except (VehicleError, TransferFailed, ChildFailed, OSError) as exc:
        error, crashed = str(exc), isinstance(exc, Crashed)
    finally:
        vehicle.close()
        if proxy is not None:
            proxy.close()
    landing = None if crashed else landings.landing
    return FlightRun(record, time.monotonic() - start, tlog, error, crashed, landing)


def _follow(
    vehicle: Vehicle,
    watch: CrashWatch,
    landings: LandingWatch,
    children: Children,
    total: int,
    timeout_s: float,
    budget_s: float,
    console: Console,
    label: str,
) -> None:
    """Progress bar until MISSION_CURRENT reports COMPLETE; checks the children stay alive and the
    flight within its wall-clock timeout and sim-time budget (s); a crash ends it at once, and so does
    a landing short of the mission's end (given :data:`MISSION_STATE_WAIT_S` to say COMPLETE)."""
    end = time.monotonic() + timeout_s
    landed_seen_at = None
    columns = [
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("item {task.completed:.0f}/{task.total:.0f}"),
        TextColumn("sim {task.fields[sim_t]:7.1f} s"),
        TextColumn("CTE {task.fields[cte]:6.2f} m"),
        TimeElapsedColumn(),
    ]
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task(label, total=max(total - 1, 1), sim_t=0.0, cte=0.0)
        while not vehicle.progress.finished:
            if watch.crash is not None:
                raise Crashed(watch.crash.describe())
            if landings.landing is not None:
                landed_seen_at = landed_seen_at or time.monotonic()
                if time.monotonic() - landed_seen_at > MISSION_STATE_WAIT_S:
                    raise LandedShort(
                        f"{landings.landing.describe()}, mission not complete: "
                        f"item {max(vehicle.progress.current, 0)} of {max(total - 1, 1)}"
                    )
            if time.monotonic() > end:
                raise VehicleError(
                    f"mission not complete within the timeout (at item {vehicle.progress.current})"
                )
            children.check_alive()
            pos, nav = vehicle.latest.get("GLOBAL_POSITION_INT"), vehicle.latest.get("NAV_CONTROLLER_OUTPUT")
            if pos is not None and pos.time_boot_ms / 1000 > budget_s:
                raise VehicleError(
                    f"mission not complete after {budget_s:.0f} s of sim time "
                    f"({BUDGET_FACTOR:g} x the planned time + {BUDGET_MARGIN_S:g} s), "
                    f"at item {vehicle.progress.current}"
                )
            progress.update(
                task,
                completed=max(vehicle.progress.current, 0),
                sim_t=pos.time_boot_ms / 1000 if pos else 0.0,
                cte=nav.xtrack_error if nav else 0.0,
            )
            time.sleep(0.1)
        progress.update(task, completed=max(total - 1, 1))
