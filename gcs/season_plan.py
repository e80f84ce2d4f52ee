"""A season of flights as a TOML list (pure reading and checking; no flight here).

Format (paths relative to the TOML file; every key but ``[[flight]]`` is optional)::

    controller = "trmpc"            # flight options applied to every flight: controller, airframe,
    airframe = "mh850"              #   disturbance, spread, scenario (a scenario TOML)
    scenario = "missions/olcenengo.toml"

    [[flight]]
    name = "north field"            # label (default: the field file's stem, or "default field")
    field = "fields/north.geojson"  # field to plan (default: the scenario's)
    scenario = "other.toml"         # this flight's scenario (default: the top-level one)
    date = 2026-05-04               # the day flown (a TOML date)
    wind_from_deg = 270             # wind forecast: direction it blows from, degrees clockwise from north
    wind_speed_mps = 4.0            #   and its speed (m/s)
    turbulence = "light"            # none | light | moderate | severe (default none)
    seeds = [1, 2]                  # one flight per seed (default [1])

Each (flight, seed) becomes the argument list of a flight command (`cropwing fly`'s options), so
every value is checked by the flight options' own checks (:mod:`gcs.runner.settings`).
"""

from __future__ import annotations

import datetime as dt
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from gcs.inputs import BadInput

TOP_KEYS = ("controller", "airframe", "disturbance", "spread", "scenario", "flight")
FLIGHT_KEYS = ("name", "field", "scenario", "date", "wind_from_deg", "wind_speed_mps", "turbulence", "seeds")


@dataclass(frozen=True)
class SeasonFlight:
    """One flight of the season: its label, date (ISO text or None), wind forecast (from deg, m/s),
    turbulence, seed, and the flight command's arguments (``argv``, without --out)."""

    name: str
    date: str | None
    wind_from_deg: float
    wind_speed_mps: float
    turbulence: str
    seed: int
    argv: tuple[str, ...]


def wind_ned(from_deg: float, speed_mps: float) -> tuple[float, float, float]:
    """NED wind velocity (m/s) of a wind blowing from ``from_deg`` (clockwise from north)."""
    heading = math.radians(from_deg)
    return (-speed_mps * math.cos(heading), -speed_mps * math.sin(heading), 0.0)


def _number(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise BadInput(f"{name} must be a number, got {value!r}")
    return float(value)


def _path(value, name: str, base: Path) -> str:
    if not isinstance(value, str):
        raise BadInput(f"{name} must be a file path, got {value!r}")
    path = base / value
    if not path.is_file():
        raise BadInput(f"{name} file {str(path)!r} does not exist")
    return str(path)


def read_season(path: Path) -> list[SeasonFlight]:
    """The flights of the season file ``path`` in file order, seeds inner; BadInput with a one-line
    reason (naming the flight and key) for a file that cannot be used."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise BadInput(f"cannot read season file {str(path)!r}: {exc.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise BadInput(f"season file {str(path)!r} is not TOML: {exc}") from None
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise BadInput(f"season file: unknown key {unknown[0]!r} (known: {', '.join(TOP_KEYS)})")
    base = Path(path).parent
    flights = data.get("flight")
    if not isinstance(flights, list) or not flights:
        raise BadInput("season file has no [[flight]] table")
    common: list[str] = []
    for key in ("controller", "airframe", "disturbance", "spread"):
        if key in data:
            common += [f"--{key}={data[key]}"]
    out: list[SeasonFlight] = []
    for n, entry in enumerate(flights, 1):
        where = f"flight {n}"
        unknown = sorted(set(entry) - set(FLIGHT_KEYS))
        if unknown:
            raise BadInput(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(FLIGHT_KEYS)})")
        argv = list(common)
        field = entry.get("field")
        if field is not None:
            argv.insert(0, _path(field, f"{where}: field", base))
        scenario = entry.get("scenario", data.get("scenario"))
        if scenario is not None:
            argv.append(f"--scenario={_path(scenario, f'{where}: scenario', base)}")
        date = entry.get("date")
        if date is not None and not isinstance(date, dt.date):
            raise BadInput(f"{where}: date must be a TOML date like 2026-05-04, got {date!r}")
        from_deg = _number(entry.get("wind_from_deg", 0.0), f"{where}: wind_from_deg")
        speed = _number(entry.get("wind_speed_mps", 0.0), f"{where}: wind_speed_mps")
        if speed < 0:
            raise BadInput(f"{where}: wind_speed_mps {speed!r} must be >= 0")
        turbulence = entry.get("turbulence", "none")
        seeds = entry.get("seeds", [1])
        if not isinstance(seeds, list) or not seeds or not all(type(s) is int for s in seeds):
            raise BadInput(f"{where}: seeds must be a list of integers, got {seeds!r}")
        name = entry.get("name") or (Path(field).stem if field else "default field")
        wind = ",".join(f"{v:.6g}" for v in wind_ned(from_deg, speed))
        for seed in seeds:
            out.append(
                SeasonFlight(
                    str(name),
                    date.isoformat() if date is not None else None,
                    from_deg,
                    speed,
                    str(turbulence),
                    seed,
                    (*argv, f"--wind={wind}", f"--turbulence={turbulence}", f"--seed={seed}"),
                )
            )
    return out
