"""`cropwing autopilot`: the flight software process (MAVLink vehicle on the plant, in lockstep)."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from autopilot.build import BuildError, VehicleConfig, build_vehicle, parse_sets
from autopilot.control.registry import CONTROLLERS
from autopilot.link.mavconn import MavConn, TlogFile
from autopilot.link.signing import load_key
from autopilot.link.transport import open_transport
from autopilot.loop import Loop
from autopilot.mavlink.plant import PlantLink
from autopilot.modes import Identity
from autopilot.vehicle import RECORD_LINK
from mavwire.links import BadLink, parse_link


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
    p.add_argument("--controller", choices=CONTROLLERS.names, help="controller (sets CTRL_TYPE for this run)")
    p.add_argument(
        "--airframe",
        default="mh850",
        help="the airframe flown (default mh850): the controller flies that airframe's shipped design "
        "and cruises at its design airspeed",
    )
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
        help=f"where the parameter, mission and flight files live (default {_default_state_dir()}); "
        "the flight file (home, current item, armed) lets a killed autopilot resume in RESTART_MODE",
    )
    p.add_argument("--params", type=Path, help="parameter file (default STATE_DIR/params.parm)")
    p.add_argument("--mission-file", type=Path, help="persisted mission (default STATE_DIR/mission.json)")
    p.add_argument("--tlog", type=Path, help="record the GCS links (and full-rate telemetry) to this .tlog")
    p.add_argument("--tlog-plant", type=Path, help="record the plant link to this .tlog")
    p.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="sign the GCS links and the plant link with this MAVLink 2 key (64 hex digits or a passphrase)",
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


def link_counts(names: list[str], conns: list[MavConn]) -> list[str]:
    """One line per GCS link: frames that did not parse and, with a key, frames accepted and dropped
    by reason (the figures a fuzz or an attack is judged by)."""
    out = []
    for name, conn in zip(names, conns, strict=True):
        text = f"link {name} bad_frames={conn.bad_frames}"
        if conn.signing is not None:
            c = conn.signing.counts
            text += (
                f" signed_accepted={c.accepted} dropped={c.dropped} unsigned={c.unsigned} "
                f"bad_signature={c.bad_signature} replayed={c.replayed} stale_stream={c.stale_stream}"
            )
        out.append(text)
    return out


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    try:
        sim_url = parse_link(args.sim, ("tcp", "serial"))
        urls = [
            parse_link(u, ("udpout", "udpin", "tcpin", "serial"))
            for u in [args.gcs, args.api, *args.link]
            if u != "none"
        ]
    except BadLink as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return 2
    state_dir = args.state_dir or _default_state_dir()
    try:
        sets = parse_sets(args.set)
    except ValueError as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return 2
    config = VehicleConfig(
        identity=Identity(args.identity),
        controller=args.controller,
        artifact=args.artifact,
        airframe=args.airframe,
        seed=args.seed,
        sets=sets,
        param_path=args.params or state_dir / "params.parm",
        mission_path=args.mission_file or state_dir / "mission.json",
        flight_path=state_dir / "flight.json",
        links=tuple(range(len(urls))) + ((RECORD_LINK,) if args.tlog else ()),
        wall_unix_start_s=time.time(),
    )
    try:
        vehicle = build_vehicle(config, lambda text: print(f"cropwing autopilot: {text}", file=sys.stderr))
    except BuildError as exc:
        print(f"cropwing autopilot: {exc}", file=sys.stderr)
        return exc.status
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
    if args.tlog:
        vehicle.onboard_logs.add(args.tlog)  # ground stations may download it (LOG_*, MAVFTP /logs)
    plant_tlog = TlogFile(args.tlog_plant) if args.tlog_plant else None

    def rebuild():  # PREFLIGHT_REBOOT_SHUTDOWN: the same build, from the state files as they are now
        fresh = build_vehicle(config, lambda text: print(f"cropwing autopilot: {text}", file=sys.stderr))
        if args.tlog:
            fresh.onboard_logs.add(args.tlog)
        return fresh

    loop = Loop(vehicle, conns, PlantLink(sim_url, plant_tlog, key), tlog, rebuild=rebuild)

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
        f"controller={CONTROLLERS.name_of(vehicle.params['CTRL_TYPE'])} "
        f"airframe={args.airframe} artifact={args.artifact or 'shipped'} "
        f"sim={sim_url} links={','.join(described)} "
        f"mission={len(vehicle.store.items)} items signing={'on' if key else 'off'}",
        file=sys.stderr,
        flush=True,
    )
    try:
        loop.run()
    finally:
        print(f"cropwing autopilot: {loop.timing_summary()}", file=sys.stderr, flush=True)
        for text in link_counts(described, conns):
            print(f"cropwing autopilot: {text}", file=sys.stderr, flush=True)
        loop.close()
        if plant_tlog is not None:
            plant_tlog.close()
    return 0
