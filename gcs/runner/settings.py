"""The options every flight command takes (`cropwing fly`, `compare`, `campaign`), checked once.

The autopilot's choices (controllers, TRMPC variants, QP backends, design weight sets) and the numbers
its parameters use for them come from :mod:`autopilot.control.registry`, the autopilot's public table
of choices, so a new backend or variant needs no change here.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from autopilot.control.artifact import artifact_path
from autopilot.control.registry import BACKENDS, CONTROLLERS, VARIANTS, WEIGHTS
from gcs.inputs import BadInput, choice, number, parameter_settings
from gcs.planning.wind import GUST_TRIGGER_DIVISOR
from mavwire.links import BadLink, parse_link
from mavwire.signing import read_key_file

#: decimals of a degree a home is given to (the sim's own default home is given so, sim/plant.py)
HOME_DECIMALS = 9
#: the sim's choices (`cropwing sim --help`)
AIRFRAMES = ("mh850", "zagi", "aerosonde")
#: the sim's turbulence levels, the ones a plan knows (gcs.planning.wind)
TURBULENCE = tuple(GUST_TRIGGER_DIVISOR)
DISTURBANCES = ("none", "paper")


@dataclass
class Settings:
    """A flight's settings, checked. Units SI: wind m/s NED, spread a fraction, timeout wall seconds;
    ``speed`` sim seconds per wall second, None = as fast as possible; ``variant``, ``backend`` and
    ``weights`` None = the autopilot's default; ``params``: autopilot parameters set for the flight."""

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
    params: dict[str, float] = field(default_factory=dict)
    #: board delay the HIL link adds (s, a multiple of the 0.05 s board period)
    hil_delay_s: float = 0.0
    #: a design artifact file the autopilot flies instead of the shipped one (`cropwing compare`'s retune)
    artifact: Path | None = None
    #: where the flight starts, (lat deg, lon deg, ground alt m AMSL): ``--home``, else the home of what
    #: is flown (:func:`with_home`); None = the sim's own default
    home: tuple[float, float, float] | None = None
    #: which field of a file holding several (name or attribute value, ``KEY=VALUE``); None = the only one
    field_name: str | None = None
    #: the MAVLink 2 key file the autopilot signs with (``--signing-key``) and its secret, which the
    #: runner's own link signs with; None: unsigned
    signing_key: Path | None = None
    signing_secret: bytes | None = field(default=None, repr=False)
    #: more autopilot links for the flight (``--link``: another ground station, a fuzzer), as URLs
    links: tuple[str, ...] = ()
    #: the wind (m/s NED) a field is planned for when it differs from the wind flown (``--plan-wind``);
    #: None = plan for the wind flown (:meth:`plan_forecast`)
    plan_wind: tuple[float, float, float] | None = None
    #: the sim's battery capacity (mAh, ``--battery-mah``) instead of the airframe's; None = the airframe's
    battery_mah: float | None = None

    def plan_turbulence(self) -> str | None:
        """The turbulence level to plan a field for: the one flown; None (no turbulence flown) = the
        scenario's own ``[wind]`` turbulence."""
        return None if self.turbulence == "none" else self.turbulence

    def plan_forecast(self) -> tuple[float, float, float] | None:
        """The wind (m/s NED) to plan a field for: ``--plan-wind``, else the wind flown when there is
        one; None = the scenario's own ``[wind]`` forecast (still air without one)."""
        if self.plan_wind is not None:
            return self.plan_wind
        return self.wind if any(self.wind[:2]) else None

    def choice_params(self) -> dict[str, int]:
        """The autopilot parameters that select the chosen variant, backend and weights (by number)."""
        chosen = (
            ("CTRL_VARIANT", VARIANTS, self.variant),
            ("CTRL_BACKEND", BACKENDS, self.backend),
            ("CTRL_WEIGHTS", WEIGHTS, self.weights),
        )
        return {name: table.code(value) for name, table, value in chosen if value is not None}


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    """The flight options; a command adds its own after them."""
    p = argparse.ArgumentParser(prog=prog, description=description)
    p.add_argument(
        "target",
        nargs="?",
        metavar="FIELD|PLAN",
        help="field file to plan (GeoJSON, KML, WKT, Shapefile, GeoPackage, ISOXML TaskData), or a "
        ".plan / .waypoints / QGC WPL .txt mission to fly (default: the paper's field)",
    )
    p.add_argument(
        "--field",
        metavar="NAME",
        help="the field to fly when the file holds several (its name or an attribute value, KEY=VALUE)",
    )
    p.add_argument(
        "--scenario", metavar="FILE", help="scenario TOML (sensor, altitude, speeds); default the paper's"
    )
    p.add_argument(
        "--airframe", default="mh850", help=f"{', '.join(AIRFRAMES)} or a .toml path (default mh850)"
    )
    p.add_argument("--controller", default="trmpc", help=f"{'|'.join(CONTROLLERS.names)} (default trmpc)")
    p.add_argument("--variant", help=f"TRMPC variant: {'|'.join(VARIANTS.names)} (default: the autopilot's)")
    p.add_argument(
        "--backend", help=f"TRMPC QP solver: {'|'.join(BACKENDS.names)} (default: the autopilot's)"
    )
    p.add_argument(
        "--weights", help=f"design weight set: {'|'.join(WEIGHTS.names)} (default: the autopilot's)"
    )
    p.add_argument(
        "--wind",
        default="0,0,0",
        metavar="N,E,D",
        help="steady wind, m/s NED, the way the air moves (default 0,0,0; negative: --wind=-4,2,0); "
        "a field is planned for it",
    )
    p.add_argument(
        "--plan-wind",
        metavar="N,E,D",
        help="plan the field for this wind forecast (m/s NED) instead of the wind flown, e.g. a "
        "forecast that is off (0,0,0: the still-air plan); a .plan / .waypoints is flown as it is",
    )
    p.add_argument(
        "--home",
        metavar="LAT,LON,ALT",
        help="start here: deg, deg, ground m AMSL (default: the home of the field or plan flown; "
        "south or west: --home=-33.9,-70.6,500)",
    )
    p.add_argument(
        "--battery-mah",
        metavar="MAH",
        help="the sim's battery capacity in mAh instead of the airframe's (a short pack: the battery "
        "failsafe's RTL and landing)",
    )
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
    p.add_argument(
        "--out", metavar="DIR", help=f"report folder (default flights/{prog.split()[-1]}-YYYYmmdd-HHMMSS)"
    )
    p.add_argument("--timeout", default="900", metavar="S", help="give up after this many wall seconds (900)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="MAVLink 2 signing: the autopilot signs its links with this key file (64 hex digits or a "
        "passphrase) and refuses unsigned state changes; the flight's own link signs with it too, and the "
        "sim lets only signed frames step the plant",
    )
    p.add_argument(
        "--link",
        action="append",
        default=[],
        metavar="URL",
        help="another autopilot link for the flight, e.g. udpin:127.0.0.1:14551 for a second ground "
        "station (repeatable)",
    )
    return p


def settings_from(args: argparse.Namespace, now: time.struct_time, command: str = "fly") -> Settings:
    """Checked settings (the default report folder is flights/COMMAND-YYYYmmdd-HHMMSS at ``now``);
    raises BadInput naming the first bad value."""
    parts = args.wind.split(",")
    if len(parts) != 3:
        raise BadInput(f"--wind must be N,E,D in m/s, got {args.wind!r}")
    wind = tuple(number(v, "--wind") for v in parts)
    plan_wind = None
    if getattr(args, "plan_wind", None) is not None:
        plan_parts = args.plan_wind.split(",")
        if len(plan_parts) != 3:
            raise BadInput(f"--plan-wind must be N,E,D in m/s, got {args.plan_wind!r}")
        plan_wind = tuple(number(v, "--plan-wind") for v in plan_parts)
    battery_mah = None
    if getattr(args, "battery_mah", None) is not None:
        battery_mah = number(args.battery_mah, "--battery-mah")
        if not 1.0 <= battery_mah <= 1.0e6:
            raise BadInput(f"--battery-mah must be within 1..1e6 mAh, got {args.battery_mah!r}")
    spread = number(args.spread, "--spread")
    if not 0.0 <= spread <= 0.5:
        raise BadInput(f"--spread {args.spread!r} must be within 0..0.5")
    try:
        seed = int(args.seed)
    except ValueError:
        raise BadInput(f"--seed must be an integer, got {args.seed!r}") from None
    if args.speed == "max":
        speed = None
    else:
        speed = number(args.speed, "--speed")
        if speed <= 0:
            raise BadInput(f"--speed must be max or a positive factor, got {args.speed!r}")
    timeout = number(args.timeout, "--timeout")
    if timeout <= 0:
        raise BadInput(f"--timeout must be positive seconds, got {args.timeout!r}")
    if args.airframe not in AIRFRAMES and not (
        args.airframe.endswith(".toml") and Path(args.airframe).is_file()
    ):
        raise BadInput(
            f"--airframe {args.airframe!r} is neither {', '.join(AIRFRAMES)} nor an existing .toml"
        )
    if args.airframe in AIRFRAMES and not artifact_path(args.airframe).is_file():
        raise BadInput(
            f"--airframe {args.airframe}: no controller design ships for it "
            "(`cropwing design --airframe` says why)"
        )
    for path, name in ((args.target, "FIELD|PLAN"), (args.scenario, "--scenario")):
        if path is not None and not Path(path).is_file():
            raise BadInput(f"{name} file {path!r} does not exist")
    if command == "campaign" and (args.signing_key or args.link):
        raise BadInput("--signing-key and --link: a campaign flies in this process, with no MAVLink link")
    params = parameter_settings(args.set)
    home = parse_home(args.home) if args.home is not None else None
    out = Path(args.out) if args.out else Path("flights") / time.strftime(f"{command}-%Y%m%d-%H%M%S", now)
    return Settings(
        args.target,
        args.scenario,
        args.airframe,
        choice(args.controller, CONTROLLERS, "--controller"),
        choice(args.variant, VARIANTS, "--variant"),
        choice(args.backend, BACKENDS, "--backend"),
        choice(args.weights, WEIGHTS, "--weights"),
        wind,
        choice(args.turbulence, TURBULENCE, "--turbulence"),
        choice(args.disturbance, DISTURBANCES, "--disturbance"),
        spread,
        seed,
        speed,
        out,
        timeout,
        args.json,
        params,
        home=home,
        field_name=args.field,
        signing_key=Path(args.signing_key) if args.signing_key else None,
        signing_secret=_secret(args.signing_key),
        links=tuple(_link(u) for u in args.link),
        plan_wind=plan_wind,
        battery_mah=battery_mah,
    )


def _secret(path: str | None) -> bytes | None:
    """The secret of ``--signing-key`` (None without one); BadInput naming the file if unusable."""
    if path is None:
        return None
    try:
        return read_key_file(path)
    except ValueError as exc:
        raise BadInput(f"--signing-key: {exc}") from None


def _link(url: str) -> str:
    """A ``--link`` URL the autopilot takes; BadInput naming it otherwise."""
    try:
        parse_link(url, ("udpout", "udpin", "tcpin", "serial"))
    except BadLink as exc:
        raise BadInput(f"--link: {exc}") from None
    return url


def parse_home(text: str) -> tuple[float, float, float]:
    """``LAT,LON,ALT`` (deg, deg, m AMSL) checked; BadInput naming --home otherwise."""
    parts = text.split(",")
    if len(parts) != 3:
        raise BadInput(f"--home must be LAT,LON,ALT (deg, deg, m AMSL), got {text!r}")
    lat, lon, alt = (number(v, "--home") for v in parts)
    if not (-89.0 <= lat <= 89.0 and -180.0 <= lon <= 180.0 and -400.0 <= alt <= 9000.0):
        raise BadInput(f"--home must be lat -89..89, lon -180..180, alt -400..9000 m, got {text!r}")
    return (lat, lon, alt)


def with_home(s: Settings, home: tuple[float, float, float] | None) -> Settings:
    """``s`` starting at ``home`` (the mission's) unless ``--home`` chose already. Latitude and longitude
    are rounded to HOME_DECIMALS (0.1 mm), as the sim gives its own default home: a plan's home that
    went through the planner's local frame and back starts the sim where an in-process flight starts."""
    if s.home is not None or home is None:
        return s
    lat, lon, alt = (float(v) for v in home)
    return replace(s, home=(round(lat, HOME_DECIMALS), round(lon, HOME_DECIMALS), alt))
