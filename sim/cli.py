"""`cropwing sim` (the HIL server), `cropwing sim trim` and `cropwing sim linearize`.

Exit status 0 ok, 2 bad input (one line naming the value), 1 failure. With ``--json`` exactly one JSON
object goes to stdout; human text goes to stderr (server) or stdout (trim/linearize without --json).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time

from mavwire.links import BadLink, parse_link

DEFAULT_LISTEN = "tcp:127.0.0.1:4560"


class BadInput(Exception):
    """A user-supplied value is wrong; the message names it."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, as the CLI contract asks
        raise BadInput(message)


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise BadInput(f"{what} must be {n} comma-separated numbers, got {text!r}")
    return values


def _listen(text: str) -> tuple[str, int]:
    """--listen tcp:HOST:PORT (the sim is the server, so port 0 asks for any free port)."""
    kind, _, rest = text.partition(":")
    try:
        url = parse_link(f"tcpin:{rest}" if kind == "tcp" else text, ("tcpin",))
    except BadLink:
        raise BadInput(f"--listen must be tcp:HOST:PORT with a port 0..65535, got {text!r}") from None
    return url.host, url.port


def _serial(text: str) -> tuple[str, int]:
    try:
        url = parse_link(f"serial:{text}", ("serial",))
    except BadLink:
        raise BadInput(f"--serial must be DEVICE:BAUD, got {text!r}") from None
    return url.host, url.port


def _speed(text: str) -> float | None:
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise BadInput(f"--speed must be max or a positive factor, got {text!r}")
    return value


def _airframe(name: str):
    from sim.airframe import AirframeError, load_airframe

    try:
        return load_airframe(name)
    except AirframeError as exc:
        raise BadInput(str(exc)) from None


def _server_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cropwing sim",
        description=(
            "Run the 6-DOF plant as a MAVLink 2 HIL lockstep server (docs/hil-link.md). Subcommands: "
            "`cropwing sim trim`, `cropwing sim linearize` (see their --help)."
        ),
    )
    p.add_argument("--airframe", default="mh850", help="mh850, zagi, aerosonde or a .toml path")
    p.add_argument("--listen", default=DEFAULT_LISTEN, help="tcp:HOST:PORT to serve on (port 0 = any free)")
    p.add_argument("--serial", help="DEVICE:BAUD: serve the same link on a serial port (a real board)")
    p.add_argument("--board-period", type=float, default=0.05, help="seconds of physics per actuator message")
    p.add_argument("--speed", default="1", help="max, or sim seconds per wall second (default 1 = real time)")
    p.add_argument("--seed", type=int, default=1, help="seed of every random stream")
    p.add_argument("--wind", default="0,0,0", help="steady wind N,E,D in m/s (the way the air moves)")
    p.add_argument("--turbulence", default="none", help="none|light|moderate|severe (MIL-F-8785C Dryden)")
    p.add_argument("--disturbance", default="none", help="none|paper (the paper's additive W_long/W_lat)")
    p.add_argument("--spread", type=float, default=0.0, help="uniform +- spread of V0, m, J (0.1 = 10 %%)")
    p.add_argument("--home", help="LAT,LON,ALT of home (deg, deg, m AMSL); default: SW corner of the field")
    p.add_argument("--heading", type=float, default=0.0, help="initial heading, degrees from north")
    p.add_argument("--airspeed", type=float, default=13.5, help="initial airspeed, m/s")
    p.add_argument("--altitude", type=float, default=100.0, help="initial altitude above home, m")
    p.add_argument(
        "--start",
        default="air",
        help="air: airborne at trim, --altitude over home (default); ground: at rest on the belly at home",
    )
    p.add_argument(
        "--battery-mah",
        type=float,
        help="battery capacity in mAh instead of the airframe's [battery] table's (sim/battery.py)",
    )
    p.add_argument("--log", help="ground-truth log FILE.csv or FILE.npz (one row per board tick)")
    p.add_argument("--duration", type=float, help="stop after this many simulated seconds")
    p.add_argument("--resend", type=float, default=1.0, help="wall s before an unanswered tick is re-sent")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="MAVLink 2 signing key file (as the autopilot's): only signed frames can step the plant",
    )
    return p


def _trim_parser(prog: str, linearize: bool) -> argparse.ArgumentParser:
    what = "decoupled linear models (continuous and ZOH)" if linearize else "the trim state"
    p = _Parser(prog=prog, description=f"Print {what} of an airframe at a flight condition.")
    p.add_argument("--airframe", default="mh850", help="mh850, zagi, aerosonde or a .toml path")
    p.add_argument("--speed", type=float, default=13.5, help="airspeed, m/s")
    p.add_argument("--alt", type=float, default=100.0, help="altitude AMSL, m (sets the ISA density)")
    p.add_argument("--gamma", type=float, default=0.0, help="flight-path angle, degrees (climb positive)")
    p.add_argument("--radius", type=float, default=math.inf, help="turn radius, m (+ right; default inf)")
    if linearize:
        p.add_argument("--ts", default="0.1", help="discretisation period, s (none = continuous only)")
        p.add_argument("--psi", action="store_true", help="include heading psi in the lateral model")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return p


def _trim_dict(af, tr) -> dict:
    return {
        "airframe": af.name,
        "airspeed_mps": tr.airspeed,
        "altitude_m": tr.altitude,
        "gamma_rad": tr.gamma,
        "turn_radius_m": None if math.isinf(tr.turn_radius) else tr.turn_radius,
        "alpha_rad": tr.alpha,
        "beta_rad": tr.beta,
        "phi_rad": tr.phi,
        "theta_rad": tr.theta,
        "elevator_rad": tr.elevator,
        "aileron_rad": tr.aileron,
        "throttle": tr.throttle,
        "elevon_right_rad": tr.elevon_right,
        "elevon_left_rad": tr.elevon_left,
        "thrust_n": tr.thrust,
        "residual": tr.residual,
    }


def _trim_main(argv: list[str], linearize: bool) -> int:
    from sim.linearize import linearize as do_linearize
    from sim.trim import TrimError, trim

    prog = "cropwing sim linearize" if linearize else "cropwing sim trim"
    args = _trim_parser(prog, linearize).parse_args(argv)
    af = _airframe(args.airframe)
    for name in ("speed", "alt", "gamma"):
        if not math.isfinite(getattr(args, name)):
            raise BadInput(f"--{name} must be finite, got {getattr(args, name)!r}")
    ts = None
    if linearize and args.ts.lower() not in ("none", "0"):
        try:
            ts = float(args.ts)
        except ValueError:
            ts = math.nan
        if not (math.isfinite(ts) and ts > 0):
            raise BadInput(f"--ts must be a positive period in seconds or none, got {args.ts!r}")
    cond = dict(
        airspeed=args.speed, altitude=args.alt, gamma=math.radians(args.gamma), turn_radius=args.radius
    )
    try:
        if linearize:
            lm = do_linearize(af, ts=ts, include_psi=args.psi, **cond)
            tr = lm.trim
        else:
            tr = trim(af, **cond)
    except TrimError as exc:
        raise BadInput(str(exc)) from None
    out = {"trim": _trim_dict(af, tr)} if linearize else _trim_dict(af, tr)
    if linearize:
        for key, model in (("lon", lm.lon), ("lat", lm.lat)):
            out[key] = {
                "states": list(model.states),
                "inputs": list(model.inputs),
                "A": model.A.tolist(),
                "B": model.B.tolist(),
                "Ad": None if model.Ad is None else model.Ad.tolist(),
                "Bd": None if model.Bd is None else model.Bd.tolist(),
                "ts": model.ts,
                "x_trim": model.x_trim.tolist(),
                "u_trim": model.u_trim.tolist(),
            }
        out["modes"] = lm.modes
    if args.json:
        print(json.dumps(out))
        return 0
    t = out["trim"] if linearize else out
    print(
        f"{af.name} ({af.description}) at {t['airspeed_mps']} m/s, {t['altitude_m']} m AMSL, "
        f"gamma {args.gamma} deg, radius {'inf' if t['turn_radius_m'] is None else t['turn_radius_m']} m"
    )
    for key in ("alpha", "beta", "phi", "theta", "elevator", "aileron", "elevon_right", "elevon_left"):
        print(f"  {key:<13} {math.degrees(t[key + '_rad']):9.4f} deg  ({t[key + '_rad']:.6f} rad)")
    print(f"  {'throttle':<13} {t['throttle']:9.4f}\n  {'thrust':<13} {t['thrust_n']:9.4f} N")
    if linearize:
        import numpy as np

        with np.printoptions(precision=5, suppress=True, linewidth=120):
            for key, model in (("longitudinal", lm.lon), ("lateral", lm.lat)):
                print(f"{key}: x = {list(model.states)}, u = {list(model.inputs)}")
                print(f"A =\n{model.A}\nB =\n{model.B}")
                if model.Ad is not None:
                    print(f"Ad (Ts = {model.ts} s) =\n{model.Ad}\nBd =\n{model.Bd}")
        for name, mode in lm.modes.items():
            print(
                f"  mode {name:<13} eig {mode['eigenvalue'][0]:+.4f} +- {mode['eigenvalue'][1]:.4f}j  "
                f"wn {mode['wn_radps']:.4f} rad/s  zeta {mode['zeta']:.4f}"
            )
    return 0


def _signing(path: str | None):
    """The plant link's signing check for ``--signing-key`` (None without one)."""
    if path is None:
        return None
    from mavwire.signing import LinkSigning, load_key

    try:
        return LinkSigning(load_key(path, time.time()), link_id=0)
    except ValueError as exc:
        raise BadInput(f"--signing-key: {exc}") from None


def _server_main(argv: list[str]) -> int:
    args = _server_parser().parse_args(argv)
    from sim.hil import SerialEndpoint, TcpEndpoint, serve
    from sim.plant import DEFAULT_HOME, Plant, PlantConfig
    from sim.trim import TrimError
    from sim.truthlog import TruthLog

    af = _airframe(args.airframe)
    speed = _speed(args.speed)
    n = round(args.board_period / 0.01)
    if n < 1 or abs(n * 0.01 - args.board_period) > 1e-9:
        raise BadInput(f"--board-period must be a positive multiple of 0.01 s, got {args.board_period!r}")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise BadInput(f"--duration must be a positive number of seconds, got {args.duration!r}")
    if not (math.isfinite(args.resend) and args.resend > 0):
        raise BadInput(f"--resend must be a positive number of seconds, got {args.resend!r}")
    if args.battery_mah is not None:
        if af.battery is None:
            raise BadInput(f"--battery-mah: airframe {af.name!r} has no [battery] table")
        if not (math.isfinite(args.battery_mah) and 1.0 <= args.battery_mah <= 1.0e6):
            raise BadInput(f"--battery-mah must be within 1..1e6 mAh, got {args.battery_mah!r}")
    link = _serial(args.serial) if args.serial else _listen(args.listen)
    signing = _signing(args.signing_key)
    home = _floats(args.home, 3, "--home") if args.home else DEFAULT_HOME
    cfg = PlantConfig(
        seed=args.seed,
        wind_ned=_floats(args.wind, 3, "--wind"),
        turbulence=args.turbulence,
        disturbance=args.disturbance,
        spread=args.spread,
        home=home,
        heading_rad=math.radians(args.heading),
        airspeed=args.airspeed,
        altitude=args.altitude,
        start=args.start,
        battery_mah=args.battery_mah,
    )
    try:
        cfg.validate()
        plant = Plant(af, cfg)
    except (ValueError, TrimError) as exc:
        raise BadInput(str(exc)) from None
    spread = plant.spread
    meta = {
        "airframe": af.name,
        "airframe_source": af.source,
        "seed": cfg.seed,
        "wind_ned_mps": cfg.wind_ned,
        "turbulence": cfg.turbulence,
        "disturbance": cfg.disturbance,
        "spread": cfg.spread,
        "spread_factors": {
            "airspeed": spread.airspeed_factor,
            "mass": spread.mass_factor,
            "inertia": spread.inertia_factor,
        },
        "home": list(home),
        "heading_deg": args.heading,
        "start": cfg.start,
        "board_period_s": args.board_period,
        "battery_mah": None if plant.battery is None else plant.battery.spec.capacity_mah,
    }
    try:
        log = TruthLog(args.log, meta) if args.log else None
    except (OSError, ValueError) as exc:
        raise BadInput(f"--log {args.log!r}: {exc}") from None
    try:
        endpoint = SerialEndpoint(*link, signing) if args.serial else TcpEndpoint(*link, signing)
    except (OSError, ValueError) as exc:
        if log is not None:
            log.close()
        print(f"cropwing sim: cannot open the link {args.serial or args.listen}: {exc}", file=sys.stderr)
        return 1
    pack = plant.battery.spec if plant.battery is not None else None
    print(
        f"sim: {af.name}, seed {cfg.seed}, spread factors V0 {spread.airspeed_factor:.4f} "
        f"m {spread.mass_factor:.4f} J {spread.inertia_factor:.4f}"
        + (f", battery {pack.cells}S {pack.capacity_mah:g} mAh" if pack is not None else ", no battery"),
        file=sys.stderr,
        flush=True,
    )
    stopping = []

    def on_signal(signum, frame):
        stopping.append(signum)

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    print(f"sim: listening on {endpoint.describe()}", file=sys.stderr, flush=True)
    try:
        stats = serve(
            plant,
            endpoint,
            board_period=args.board_period,
            speed=speed,
            log=log,
            duration_s=args.duration,
            resend_s=args.resend,
            stop=lambda: bool(stopping),
        )
    finally:
        endpoint.close()
    if log is not None:
        log.close({"link": vars(stats)})
    if plant.battery is not None:
        r = plant.battery.reading()
        print(
            f"sim: battery used {r.consumed_mah:.0f} mAh, {r.consumed_wh:.2f} Wh; {r.voltage_v:.2f} V, "
            f"{100 * r.remaining:.1f} % left{' (flat: cut off)' if r.flat else ''}",
            file=sys.stderr,
            flush=True,
        )
    print(
        f"sim: stopped at t={plant.truth.time_s:.2f} s; ticks {stats.ticks}, answers {stats.answers}, "
        f"bad frames {stats.bad_frames}, unexpected {stats.unexpected}, stale {stats.stale}, "
        f"bad controls {stats.bad_controls}, re-sent {stats.resent}, connections {stats.connections}; "
        f"peers {stats.peers}, frames read {stats.frames_read}, dropped {stats.dropped}"
        f"{f' (unsigned {signing.counts.dropped})' if signing is not None else ''}, "
        f"closed for garbage {stats.closed}",
        file=sys.stderr,
        flush=True,
    )
    return 0


def main(argv: list[str]) -> int:
    """``cropwing sim [...]``, ``cropwing sim trim [...]``, ``cropwing sim linearize [...]``."""
    try:
        if argv and argv[0] == "trim":
            return _trim_main(argv[1:], linearize=False)
        if argv and argv[0] == "linearize":
            return _trim_main(argv[1:], linearize=True)
        return _server_main(argv)
    except BadInput as exc:
        print(f"cropwing sim: error: {exc}", file=sys.stderr)
        return 2
