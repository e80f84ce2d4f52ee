"""`cropwing autopilot`: the flight software process (MAVLink vehicle on the plant, in lockstep)."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from pathlib import Path

from autopilot.estimator import TruthEstimator
from autopilot.hil import PlantLink
from autopilot.link.mavconn import MavConn, TlogFile
from autopilot.link.signing import load_key
from autopilot.link.transport import open_transport
from autopilot.link.url import parse_url
from autopilot.loop import Loop
from autopilot.mission.store import MissionStore
from autopilot.modes import Identity
from autopilot.params import PID_GAIN_PARAMS, Params, pid_specs
from autopilot.vehicle import RECORD_LINK, Vehicle

CONTROLLERS = ("trmpc", "pid", "lqr")
VARIANTS = ("mayne", "chisci", "paper")
BACKENDS = ("daqp", "osqp", "clarabel")
WEIGHTS = ("default", "paper")


def _default_state_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return Path(base) / "cropwing" / "autopilot"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cropwing autopilot",
        description="Run the autopilot: a MAVLink vehicle (ArduPilot Plane identity by default) flying the "
        "plant over the HIL lockstep link. Prints a ready line on stderr.",
    )
    p.add_argument("--sim", default="tcp:127.0.0.1:4560", help="plant link: tcp:HOST:PORT or serial:DEV:BAUD")
    p.add_argument("--gcs", default="udpout:127.0.0.1:14550", help="GCS link URL, or 'none'")
    p.add_argument("--api", default="udpout:127.0.0.1:14540", help="API (MAVSDK) link URL, or 'none'")
    p.add_argument(
        "--link",
        action="append",
        default=[],
        metavar="URL",
        help="another link: udpout:/udpin:/tcpin:HOST:PORT or serial:DEV:BAUD (repeatable)",
    )
    p.add_argument("--identity", choices=[i.value for i in Identity], default="ardupilot")
    p.add_argument("--controller", choices=CONTROLLERS, help="controller (sets CTRL_TYPE for this run)")
    p.add_argument(
        "--artifact",
        type=Path,
        metavar="FILE",
        help="fly this design artifact (e.g. from `cropwing design --q-lat-phi F --out FILE`) "
        "instead of the shipped one CTRL_WEIGHTS picks",
    )
    p.add_argument(
        "--state-dir",
        type=Path,
        help=f"where the parameter and mission files live (default {_default_state_dir()})",
    )
    p.add_argument("--params", type=Path, help="parameter file (default STATE_DIR/params.parm)")
    p.add_argument("--mission-file", type=Path, help="persisted mission (default STATE_DIR/mission.json)")
    p.add_argument("--tlog", type=Path, help="record the GCS links (and full-rate telemetry) to this .tlog")
    p.add_argument("--tlog-plant", type=Path, help="record the plant link to this .tlog")
    p.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="sign the GCS links with this MAVLink 2 key (64 hex digits or a passphrase)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the estimator's noise generator")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter for this run (repeatable)",
    )
    return p


def controller_factory(airframe: str = "mh850", artifact=None):
    """``make(params) -> Controller`` as the vehicle core calls it whenever a CTRL_* parameter
    changes: kind, variant, backend and PID gains from the parameters; the design from ``artifact``
    (an :class:`~autopilot.control.artifact.Artifact`) when given, else the shipped one for
    ``airframe`` and CTRL_WEIGHTS."""
    from autopilot.control.factory import make_controller

    def make(params: Params):
        gains = {attr: params[name] for name, attr in PID_GAIN_PARAMS.items()}
        return make_controller(
            CONTROLLERS[int(params["CTRL_TYPE"])],
            variant=VARIANTS[int(params["CTRL_VARIANT"])],
            backend=BACKENDS[int(params["CTRL_BACKEND"])],
            weights=WEIGHTS[int(params["CTRL_WEIGHTS"])],
            artifact=artifact,
            gains=gains,
            airframe=airframe,
        )

    return make


def pid_defaults(artifact=None) -> dict[str, float]:
    """The PID gain parameters' defaults: the gains of ``artifact``, else of the shipped mh850 design."""
    from dataclasses import asdict

    from autopilot.control.artifact import load

    return asdict((artifact or load(None, airframe="mh850", weights="default")).pid)


def load_artifact(path: Path):
    """The design artifact at ``path``; ValueError with a one-line reason naming it."""
    from autopilot.control.artifact import load

    art = load(path)
    if art.lon is None or art.lat is None:
        raise ValueError(f"design artifact {str(path)!r} has no MPC/LQR design")
    return art


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        sim_url = parse_url(args.sim, ("tcp", "serial"))
        urls = [
            parse_url(u, ("udpout", "udpin", "tcpin", "serial"))
            for u in [args.gcs, args.api, *args.link]
            if u != "none"
        ]
    except ValueError as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return 2
    state_dir = args.state_dir or _default_state_dir()
    param_path = args.params or state_dir / "params.parm"
    mission_path = args.mission_file or state_dir / "mission.json"
    try:
        artifact = load_artifact(args.artifact) if args.artifact else None
    except ValueError as exc:
        print(f"cropwing autopilot: --artifact: {exc}", file=sys.stderr)
        return 2
    try:
        params = Params(pid_specs(pid_defaults(artifact)))
    except (OSError, ValueError) as exc:
        print(f"cropwing autopilot: cannot load the control design artifact: {exc}", file=sys.stderr)
        return 1
    if param_path.exists():
        for problem in params.load(param_path.read_text()):
            print(f"cropwing autopilot: {param_path}: {problem} (default kept)", file=sys.stderr)
    try:
        for item in args.set:
            name, sep, value = item.partition("=")
            if not sep:
                raise ValueError(f"--set {item!r}: expected NAME=VALUE")
            try:
                number = float(value)
            except ValueError:
                raise ValueError(f"--set {item!r}: value {value!r} is not a number") from None
            params.set(name, number)
        if args.controller:
            params.set("CTRL_TYPE", CONTROLLERS.index(args.controller))
    except ValueError as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return 2

    def save_params() -> None:
        param_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = param_path.with_name(param_path.name + ".tmp")
        tmp.write_text(params.dump())
        os.replace(tmp, param_path)

    store = MissionStore(mission_path)
    problem = store.load()
    if problem:
        print(f"cropwing autopilot: {problem}; starting with no mission", file=sys.stderr)
    make = controller_factory(artifact=artifact)
    try:
        make(params)
    except (ValueError, ImportError, OSError) as exc:
        kind = CONTROLLERS[int(params["CTRL_TYPE"])]
        print(f"cropwing autopilot: controller {kind}: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, ValueError) else 1
    try:
        key = load_key(args.signing_key, time.time()) if args.signing_key else None
    except ValueError as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return 2
    try:
        conns = [MavConn(open_transport(u), str(u), key, index) for index, u in enumerate(urls)]
    except (OSError, ValueError) as exc:
        print(f"cropwing autopilot: cannot open link: {exc}", file=sys.stderr)
        return 1
    tlog = TlogFile(args.tlog) if args.tlog else None
    plant_tlog = TlogFile(args.tlog_plant) if args.tlog_plant else None
    links = list(range(len(conns))) + ([RECORD_LINK] if tlog else [])
    estimator = TruthEstimator(
        args.seed,
        params["EST_NOISE_POS"],
        params["EST_NOISE_VEL"],
        math.radians(params["EST_NOISE_ATT"]),
        params["EST_WIND_TAU"],
    )
    vehicle = Vehicle(
        params, store, Identity(args.identity), make, estimator, links, save_params, time.time()
    )
    loop = Loop(vehicle, conns, PlantLink(sim_url, plant_tlog), tlog)

    def stop(signum, frame):
        loop.stopping = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    described = []
    for u, conn in zip(urls, conns, strict=True):
        port = getattr(conn.transport, "port", u.port)
        described.append(f"{u.kind}:{u.host}:{port}")
    print(
        f"cropwing autopilot: ready identity={args.identity} "
        f"controller={CONTROLLERS[int(params['CTRL_TYPE'])]} "
        f"artifact={args.artifact or 'shipped'} sim={sim_url} links={','.join(described)} "
        f"mission={len(store.items)} items signing={'on' if key else 'off'}",
        file=sys.stderr,
        flush=True,
    )
    try:
        loop.run()
    finally:
        print(f"cropwing autopilot: {loop.timing_summary()}", file=sys.stderr, flush=True)
        loop.close()
        if plant_tlog is not None:
            plant_tlog.close()
    return 0
