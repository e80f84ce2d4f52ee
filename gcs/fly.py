"""`cropwing fly`: the main job (DESIGN.md section 5).

Plans the field (or takes a .plan / .waypoints), starts `cropwing sim` and `cropwing autopilot` as
child processes on free loopback ports, uploads the mission over MAVLink with the scripting client,
arms, starts it, shows the mission progress, records the GCS link to ``flight.tlog`` (the autopilot
records the plant link to ``plant.tlog`` and its full-rate telemetry to ``vehicle.tlog``), and ends
with a summary table and a report folder. The children end with
this process, also on Ctrl-C or an error.

The summary is computed from the autopilot's onboard log ``vehicle.tlog`` (standard messages at full
rate, stamped with HIL time), so it is the same for the same seed however loaded the machine is, and
``cropwing replay OUT/vehicle.tlog`` reproduces it exactly. The GCS link's ``flight.tlog`` is what a
ground station saw: at high speed factors the vehicle paces its GCS streams by the wall clock, so its
position samples are sparser (``cropwing replay OUT/flight.tlog`` gives the same mission, shots and
coverage, and tracking figures from fewer samples). Without an onboard log (a vehicle that writes none)
the summary falls back to the GCS link's messages.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from gcs.client import Vehicle, VehicleError
from gcs.client.mission_transfer import TransferFailed
from gcs.delay import DelayProxy, ticks_for
from gcs.processes import ChildFailed, Children, cropwing_argv, terminate_on_sigterm
from gcs.report import analyse, extract, survey_file, write_report
from gcs.report.table import print_summary
from gcs.tlog import read_tlog

AIRFRAMES = ("mh850", "zagi", "aerosonde")
CONTROLLERS = ("trmpc", "pid", "lqr")
VARIANTS = {"mayne": 0, "chisci": 1, "paper": 2}
BACKENDS = {"daqp": 0, "osqp": 1, "clarabel": 2}
WEIGHTS = {"default": 0, "paper": 1}
TURBULENCE = ("none", "light", "moderate", "severe")
DISTURBANCES = ("none", "paper")


class BadInput(ValueError):
    """A command-line value that cannot be used; the message names it."""


@dataclass
class Settings:
    """The flight's settings, validated (SI units; wind m/s NED; speed None = as fast as possible)."""

    target: str | None
    scenario: str | None
    airframe: str
    controller: str
    variant: str | None
    backend: str | None
    weights: str | None
    wind: tuple[float, float, float]
    turbulence: str
    disturbance: str
    spread: float
    seed: int
    speed: float | None
    out: Path
    timeout_s: float
    json: bool
    hil_delay_s: float = 0.0
    extra_params: tuple[str, ...] = ()
    #: a design artifact file the autopilot flies instead of the shipped one (`cropwing compare`'s retune)
    artifact: Path | None = None


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cropwing fly", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument(
        "target",
        nargs="?",
        metavar="FIELD|PLAN",
        help="field (GeoJSON/KML/WKT) to plan, or a .plan/.waypoints to fly (default: the paper's)",
    )
    p.add_argument(
        "--scenario", metavar="FILE", help="scenario TOML (sensor, altitude, speeds); default the paper's"
    )
    p.add_argument(
        "--airframe", default="mh850", help=f"{', '.join(AIRFRAMES)} or a .toml path (default mh850)"
    )
    p.add_argument("--controller", default="trmpc", help=f"{'|'.join(CONTROLLERS)} (default trmpc)")
    p.add_argument("--variant", help=f"TRMPC variant: {'|'.join(VARIANTS)} (default: the autopilot's)")
    p.add_argument("--backend", help=f"TRMPC QP solver: {'|'.join(BACKENDS)} (default: the autopilot's)")
    p.add_argument("--weights", help=f"design weight set: {'|'.join(WEIGHTS)} (default: the autopilot's)")
    p.add_argument("--wind", default="0,0,0", metavar="N,E,D", help="steady wind, m/s NED (default 0,0,0)")
    p.add_argument("--turbulence", default="none", help=f"{'|'.join(TURBULENCE)} (default none)")
    p.add_argument(
        "--disturbance", default="paper", help=f"{'|'.join(DISTURBANCES)}: additive W (default paper)"
    )
    p.add_argument("--spread", default="0.1", help="uniform +- spread of V0, m, J (default 0.1, the paper's)")
    p.add_argument("--seed", default="1", help="seed of the sim's and autopilot's random streams (default 1)")
    p.add_argument("--speed", default="max", help="max, or sim seconds per wall second (default max)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set an autopilot parameter for this flight (repeatable)",
    )
    p.add_argument("--out", metavar="DIR", help="report folder (default flights/fly-YYYYmmdd-HHMMSS)")
    p.add_argument("--timeout", default="900", metavar="S", help="give up after this many wall seconds (900)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    return p


def _number(text: str, name: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise BadInput(f"{name} must be a number, got {text!r}")
    return value


def _choice(value: str | None, choices, name: str) -> str | None:
    if value is not None and value not in choices:
        raise BadInput(f"{name} {value!r} is not one of {', '.join(choices)}")
    return value


def settings_from(args: argparse.Namespace, now: time.struct_time) -> Settings:
    """Validated settings; raises BadInput naming the first bad value."""
    parts = args.wind.split(",")
    if len(parts) != 3:
        raise BadInput(f"--wind must be N,E,D in m/s, got {args.wind!r}")
    wind = tuple(_number(v, "--wind") for v in parts)
    spread = _number(args.spread, "--spread")
    if not 0.0 <= spread <= 0.5:
        raise BadInput(f"--spread {args.spread!r} must be within 0..0.5")
    try:
        seed = int(args.seed)
    except ValueError:
        raise BadInput(f"--seed must be an integer, got {args.seed!r}") from None
    if args.speed == "max":
        speed = None
    else:
        speed = _number(args.speed, "--speed")
        if speed <= 0:
            raise BadInput(f"--speed must be max or a positive factor, got {args.speed!r}")
    timeout = _number(args.timeout, "--timeout")
    if timeout <= 0:
        raise BadInput(f"--timeout must be positive seconds, got {args.timeout!r}")
    if args.airframe not in AIRFRAMES and not (
        args.airframe.endswith(".toml") and Path(args.airframe).is_file()
    ):
        raise BadInput(
            f"--airframe {args.airframe!r} is neither {', '.join(AIRFRAMES)} nor an existing .toml"
        )
    for path, name in ((args.target, "FIELD|PLAN"), (args.scenario, "--scenario")):
        if path is not None and not Path(path).is_file():
            raise BadInput(f"{name} file {path!r} does not exist")
    for item in args.set:
        if "=" not in item or not item.split("=", 1)[0]:
            raise BadInput(f"--set {item!r} must be NAME=VALUE")
    out = Path(args.out) if args.out else Path("flights") / time.strftime("fly-%Y%m%d-%H%M%S", now)
    return Settings(
        args.target,
        args.scenario,
        args.airframe,
        _choice(args.controller, CONTROLLERS, "--controller"),
        _choice(args.variant, VARIANTS, "--variant"),
        _choice(args.backend, BACKENDS, "--backend"),
        _choice(args.weights, WEIGHTS, "--weights"),
        wind,
        _choice(args.turbulence, TURBULENCE, "--turbulence"),
        _choice(args.disturbance, DISTURBANCES, "--disturbance"),
        spread,
        seed,
        speed,
        out,
        timeout,
        args.json,
        extra_params=tuple(args.set),
    )


def sim_argv(s: Settings) -> list[str]:
    return cropwing_argv(
        "sim",
        "--listen",
        "tcp:127.0.0.1:0",
        "--airframe",
        s.airframe,
        "--speed",
        "max" if s.speed is None else repr(s.speed),
        "--seed",
        str(s.seed),
        "--wind",
        ",".join(repr(w) for w in s.wind),
        "--turbulence",
        s.turbulence,
        "--disturbance",
        s.disturbance,
        "--spread",
        repr(s.spread),
    )


def autopilot_argv(s: Settings, sim_port: int, gcs_port: int, out: Path) -> list[str]:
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
    for name, table, value in (
        ("CTRL_VARIANT", VARIANTS, s.variant),
        ("CTRL_BACKEND", BACKENDS, s.backend),
        ("CTRL_WEIGHTS", WEIGHTS, s.weights),
    ):
        if value is not None:
            argv += ["--set", f"{name}={table[value]}"]
    for item in s.extra_params:
        argv += ["--set", item]
    if s.artifact is not None:
        argv += ["--artifact", str(s.artifact)]
    return argv


#: sim-time budget of a flight: this many times the planned mission time, plus a margin (s)
BUDGET_FACTOR, BUDGET_MARGIN_S = 3.0, 120.0


@dataclass
class FlightRun:
    """What one flight produced: the link's messages in order, wall time (s), and why it failed
    (None when the mission completed)."""

    messages: list
    wall_s: float
    tlog: Path
    error: str | None = None


def run_flight(
    s: Settings, items: list, out: Path, console: Console, planned_s: float, label: str = "flying"
) -> FlightRun:
    """Start sim + autopilot, upload ``items``, fly them to completion; children stopped on return.

    A flight that has not completed after ``BUDGET_FACTOR * planned_s + BUDGET_MARGIN_S`` seconds of
    sim time, or within ``s.timeout_s`` of wall time, ends with ``error`` set; what was recorded is
    kept. Ctrl-C propagates (after the children are stopped).
    """
    out.mkdir(parents=True, exist_ok=True)
    record: list = []
    tlog = out / "flight.tlog"
    start = time.monotonic()
    error = None
    proxy = None
    vehicle = Vehicle("udpin:127.0.0.1:0", tlog=str(tlog), record=record)
    try:
        with Children() as children:
            sim = children.start("sim", sim_argv(s), out / "sim.log")
            port = int(sim.wait_for_line(r"listening on tcp:[\d.]+:(\d+)", 60).group(1))
            if s.hil_delay_s > 0:
                proxy = DelayProxy(port, ticks_for(s.hil_delay_s))
                port = proxy.port
            children.start(
                "autopilot", autopilot_argv(s, port, vehicle.local_port, out), out / "autopilot.log"
            )
            vehicle.wait_ready(timeout=90)
            vehicle.upload_mission(items)
            vehicle.set_current(0)
            # AUTO before arming: the lockstep plant waits for an armed autopilot, so the mission
            # starts on the first tick, as in an in-process SIL run (gcs.sil)
            vehicle.set_mode("AUTO")
            vehicle.arm()
            budget = BUDGET_FACTOR * planned_s + BUDGET_MARGIN_S
            _follow(
                vehicle,
                children,
                len(items),
                s.timeout_s - (time.monotonic() - start),
                budget,
                console,
                label,
            )
    except (VehicleError, TransferFailed, ChildFailed, OSError) as exc:
        error = str(exc)
    finally:
        vehicle.close()
        if proxy is not None:
            proxy.close()
    return FlightRun(record, time.monotonic() - start, tlog, error)


def _follow(
    vehicle: Vehicle,
    children: Children,
    total: int,
    timeout_s: float,
    budget_s: float,
    console: Console,
    label: str,
) -> None:
    """Progress bar until MISSION_CURRENT reports COMPLETE; checks the children stay alive and the
    flight within its wall-clock timeout and sim-time budget (s)."""
    end = time.monotonic() + timeout_s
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


def load_source(prog: str, s: Settings):
    """The mission to fly for ``s`` (a field planned now, or a plan file), or None after printing a
    one-line error naming the bad input (the caller exits 2)."""
    from gcs import mission_source
    from gcs.planning.errors import PlanningError

    try:
        return mission_source.load(s.target, s.scenario)
    except PlanningError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return None


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    console = Console(stderr=True)
    try:
        s = settings_from(args, time.localtime())
    except BadInput as exc:
        print(f"cropwing fly: {exc}", file=sys.stderr)
        return 2
    from gcs import mission_source

    source = load_source("cropwing fly", s)
    if source is None:
        return 2
    terminate_on_sigterm()
    out = s.out
    try:
        out.mkdir(parents=True, exist_ok=True)
        mission_source.write_plan_files(source, out)
        survey_file.write(out / survey_file.NAME, source.survey, source.swath_width_m)
    except OSError as exc:
        print(
            f"cropwing fly: cannot write the report folder --out {str(out)!r}: {exc.strerror}",
            file=sys.stderr,
        )
        return 2
    try:
        run = run_flight(s, source.items, out, console, source.estimated_time_s)
    except KeyboardInterrupt:
        print("cropwing fly: interrupted; sim and autopilot stopped", file=sys.stderr)
        return 1
    if run.error:
        print(f"cropwing fly: {run.error} (logs in {out})", file=sys.stderr)
    onboard = out / "vehicle.tlog"
    use_onboard = onboard.is_file() and onboard.stat().st_size > 0
    flight = extract(list(read_tlog(onboard)) if use_onboard else run.messages)
    if not len(flight.position["t"]):
        return 1
    an = analyse(flight, source.survey)
    files = write_report(
        out, flight, an, f"cropwing fly ({s.controller}, seed {s.seed})", source.swath_width_m
    )
    sim_time = an.summary["flight_time_s"] or 0.0
    extra = {
        "wall_time_s": round(run.wall_s, 2),
        "real_time_factor": round(sim_time / run.wall_s, 1) if run.wall_s else None,
    }
    result = {
        **an.summary,
        **extra,
        "out": str(out),
        "tlog": str(onboard if use_onboard else run.tlog),
        "gcs_tlog": str(run.tlog),
        "report": files,
        "plan": {
            k: source.summary[k]
            for k in ("lanes", "photos", "estimated_time_s", "path_length_m")
            if k in source.summary
        },
        "settings": {
            "controller": s.controller,
            "airframe": s.airframe,
            "seed": s.seed,
            "wind_ned_mps": list(s.wind),
            "turbulence": s.turbulence,
            "disturbance": s.disturbance,
            "spread": s.spread,
            "speed": "max" if s.speed is None else s.speed,
        },
    }
    (out / "fly.json").write_text(json.dumps(result, indent=1))
    if s.json:
        print(json.dumps(result))
    else:
        print_summary(
            an.summary,
            "cropwing fly: summary",
            {"wall time [s]": extra["wall_time_s"], "real-time factor": extra["real_time_factor"]},
            console,
        )
        console.print(f"report written to {out}  (replay: cropwing replay {run.tlog})")
    return 0 if an.summary["mission_complete"] and not run.error else 1
