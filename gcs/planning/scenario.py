"""Survey scenarios: field, sensor and flight settings, loadable from TOML.

A scenario file has three tables (see ``missions/olcenengo.toml`` for the paper's)::

    [field]   path (relative to the TOML file), ground_altitude_m (home ground, m AMSL),
              name (which field of a file holding several: its name or an attribute value)
    [sensor]  kind = "footprint": side_m, front_m, reference_altitude_m
              kind = "camera": sensor_width_mm, sensor_height_mm, image_width_px, image_height_px,
                               focal_length_mm, landscape
              side_overlap_pct, front_overlap_pct, min_trigger_interval_s
    [flight]  altitude_m or gsd_cm, max_altitude_m, airspeed_mps, max_bank_deg, max_wind_mps, band_m,
              angle_deg ("auto", "wind" for lanes along the [wind] forecast, or a lane bearing,
              degrees clockwise from north), entry
              ("auto", "sw", "se", "nw", "ne"), home = [lat, lon, alt_amsl], takeoff, end ("rtl" or
              "loiter"), speed_type ("groundspeed" or "airspeed"), no_fly_margin_m
    [[no_fly]] name (optional), points = [[lat, lon], ...] (>= 3, degrees): a polygon the aircraft
              must not enter, lanes and turns alike (any number of these tables)
    [wind]    the forecast the plan is made for (gcs.planning.wind): speed_mps and from_deg (where it
              blows from, degrees clockwise from north), or north_mps and east_mps (where the air
              moves, NED); speed_margin_mps (default 2) and direction_margin_deg (default 30) for
              its error; turbulence ("none", "light", "moderate", "severe": shortens the trigger
              distance). Without it, [flight] max_wind_mps alone sizes the turns (no direction).

Degrees and percent live only here, at the edge; :class:`Scenario` holds them as given and the
planner converts.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from shapely.geometry import Polygon

from gcs.planning.camera import Camera, FootprintSensor
from gcs.planning.errors import PlanningError, read_input
from gcs.planning.wind import WindForecast

ENTRIES = ("auto", "sw", "se", "nw", "ne")
ENDS = ("rtl", "loiter")
SPEED_TYPES = {"airspeed": 0, "groundspeed": 1}


@dataclass(frozen=True)
class Scenario:
    """Everything one survey plan needs. Units in the names; angles in degrees (edge values)."""

    field_path: Path | None
    sensor: Camera | FootprintSensor
    ground_altitude_m: float = 130.0
    altitude_m: float | None = 100.0
    gsd_cm: float | None = None
    max_altitude_m: float = 120.0
    side_overlap_pct: float = 10.0
    front_overlap_pct: float = 10.0
    min_trigger_interval_s: float = 0.0
    airspeed_mps: float = 13.5
    max_bank_deg: float = 30.0
    max_wind_mps: float = 0.0
    band_m: float = 10.0
    angle_deg: float | None = None
    entry: str = "auto"
    home: tuple[float, float, float] | None = None
    takeoff: bool = False
    takeoff_pitch_deg: float = 15.0
    end: str = "rtl"
    speed_type: str = "groundspeed"
    repair: bool = False
    name: str = field(default="survey")
    #: no-fly zones, shapely Polygons in (lon, lat) degrees
    no_fly: tuple = ()
    no_fly_margin_m: float = 5.0
    #: which field of a file holding several (see gcs.planning.field_files.select)
    field_name: str | None = None
    #: the wind forecast the plan is made for; None (or a calm one) plans for still air
    wind: WindForecast | None = None
    #: lanes along the forecast wind (``angle_deg = "wind"``, ``--angle wind``)
    angle_wind: bool = False

    def __post_init__(self):
        _check(self)


def _positive(name: str, value) -> None:
    if (
        not isinstance(value, int | float)
        or isinstance(value, bool)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise PlanningError(f"{name} must be a positive number, got {value!r}")


def _check(s: Scenario) -> None:
    for name in ("airspeed_mps", "max_altitude_m"):
        _positive(name, getattr(s, name))
    if not math.isfinite(s.ground_altitude_m):
        raise PlanningError(f"ground_altitude_m {s.ground_altitude_m!r} is not a number")
    if not 0.0 < s.max_bank_deg < 80.0:
        raise PlanningError(f"max_bank_deg {s.max_bank_deg!r} is outside (0, 80) degrees")
    if s.max_wind_mps < 0 or s.max_wind_mps >= s.airspeed_mps:
        raise PlanningError(f"max_wind_mps {s.max_wind_mps!r} must be >= 0 and below the airspeed")
    if s.band_m < 0:
        raise PlanningError(f"band_m {s.band_m!r} must be >= 0")
    if not (isinstance(s.no_fly_margin_m, int | float) and s.no_fly_margin_m >= 0):
        raise PlanningError(f"no_fly_margin_m {s.no_fly_margin_m!r} must be a number >= 0")
    if s.wind is not None and s.wind.speed_mps > 0:
        s.wind.check(s.airspeed_mps, s.max_bank_deg)
    if s.min_trigger_interval_s < 0:
        raise PlanningError(f"min_trigger_interval_s {s.min_trigger_interval_s!r} must be >= 0")
    if (s.altitude_m is None) == (s.gsd_cm is None):
        raise PlanningError("give exactly one of altitude_m and gsd_cm")
    if s.altitude_m is not None:
        _positive("altitude_m", s.altitude_m)
    if s.gsd_cm is not None:
        _positive("gsd_cm", s.gsd_cm)
        if not isinstance(s.sensor, Camera):
            raise PlanningError("gsd_cm needs a camera sensor; a footprint sensor takes altitude_m")
    if s.angle_deg is not None and not math.isfinite(s.angle_deg):
        raise PlanningError(f"angle_deg {s.angle_deg!r} is not a number")
    if s.entry not in ENTRIES:
        raise PlanningError(f"entry {s.entry!r} is not one of {', '.join(ENTRIES)}")
    if s.end not in ENDS:
        raise PlanningError(f"end {s.end!r} is not one of {', '.join(ENDS)}")
    if s.speed_type not in SPEED_TYPES:
        raise PlanningError(f"speed_type {s.speed_type!r} is not one of {', '.join(SPEED_TYPES)}")
    if s.home is not None:
        lat, lon, _ = s.home
        if not -90.0 <= lat <= 90.0:
            raise PlanningError(f"home latitude {lat!r} is outside [-90, 90] (lat/lon swapped?)")
        if not -180.0 <= lon <= 180.0:
            raise PlanningError(f"home longitude {lon!r} is outside [-180, 180]")


def _sensor(table: dict) -> Camera | FootprintSensor:
    kind = table.get("kind", "footprint")
    try:
        if kind == "footprint":
            sensor = FootprintSensor(
                float(table["side_m"]), float(table["front_m"]), float(table["reference_altitude_m"])
            )
            for name in ("side_m", "front_m", "reference_altitude_m"):
                _positive(f"sensor.{name}", float(table[name]))
            return sensor
        if kind == "camera":
            cam = Camera(
                float(table["sensor_width_mm"]),
                float(table["sensor_height_mm"]),
                int(table["image_width_px"]),
                int(table["image_height_px"]),
                float(table["focal_length_mm"]),
                bool(table.get("landscape", True)),
            )
            for name in (
                "sensor_width_mm",
                "sensor_height_mm",
                "image_width_px",
                "image_height_px",
                "focal_length_mm",
            ):
                _positive(f"sensor.{name}", table[name])
            return cam
    except KeyError as exc:
        raise PlanningError(f"sensor table (kind {kind!r}) lacks {exc.args[0]!r}") from None
    except (TypeError, ValueError, OverflowError) as exc:
        raise PlanningError(f"sensor table: {exc}") from None
    raise PlanningError(f"sensor kind {kind!r} is not 'footprint' or 'camera'")


_FLIGHT_KEYS = (
    "altitude_m",
    "gsd_cm",
    "max_altitude_m",
    "airspeed_mps",
    "max_bank_deg",
    "max_wind_mps",
    "band_m",
    "entry",
    "takeoff",
    "takeoff_pitch_deg",
    "end",
    "speed_type",
    "no_fly_margin_m",
)


_FLIGHT_TEXT = ("entry", "end", "speed_type")
_FLIGHT_FLAGS = ("takeoff",)


def _number(name: str, value) -> float:
    """A TOML value that must be a finite number, as float; else a PlanningError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise PlanningError(f"{name} {value!r} is not a finite number")
    return float(value)


def _flight_value(key: str, value):
    """A [flight] setting checked for its type (the ranges are checked by :func:`_check`)."""
    if key in _FLIGHT_TEXT:
        if not isinstance(value, str):
            raise PlanningError(f"{key} {value!r} is not a string")
        return value
    if key in _FLIGHT_FLAGS:
        if not isinstance(value, bool):
            raise PlanningError(f"{key} {value!r} is not true or false")
        return value
    return _number(key, value)


def _no_fly(tables) -> tuple:
    """[[no_fly]] tables -> (lon, lat) polygons; each needs >= 3 [lat, lon] points."""
    if not isinstance(tables, list):
        raise PlanningError("no_fly must be an array of tables ([[no_fly]])")
    zones = []
    for i, table in enumerate(tables):
        label = f"no_fly zone {table.get('name', i + 1)!r}" if isinstance(table, dict) else f"no_fly {i + 1}"
        points = table.get("points") if isinstance(table, dict) else None
        if not isinstance(points, list) or len(points) < 3:
            raise PlanningError(f"{label} needs points = [[lat, lon], ...] with at least 3 points")
        ring = []
        for point in points:
            if not (
                isinstance(point, list) and len(point) == 2 and all(isinstance(v, int | float) for v in point)
            ):
                raise PlanningError(f"{label}: point {point!r} is not [lat, lon]")
            lat, lon = (float(v) for v in point)
            if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
                raise PlanningError(f"{label}: point {point!r} is outside lat [-90, 90], lon [-180, 180]")
            ring.append((lon, lat))
        zones.append(Polygon(ring))
    return tuple(zones)


_WIND_KEYS = (
    "speed_mps",
    "from_deg",
    "north_mps",
    "east_mps",
    "speed_margin_mps",
    "direction_margin_deg",
    "turbulence",
)


def _wind(table) -> WindForecast | None:
    """A [wind] table -> a forecast (see the module docstring); None without the table."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise PlanningError(f"[wind] must be a table, got {table!r}")
    unknown = set(table) - set(_WIND_KEYS)
    if unknown:
        raise PlanningError(f"unknown wind setting {sorted(unknown)[0]!r} (known: {', '.join(_WIND_KEYS)})")
    turbulence = table.get("turbulence", "none")
    if not isinstance(turbulence, str):
        raise PlanningError(f"wind turbulence {turbulence!r} is not a level name")
    values = {k: _number(f"wind {k}", v) for k, v in table.items() if k != "turbulence"}
    margins = {k: values[k] for k in ("speed_margin_mps", "direction_margin_deg") if k in values}
    margins["turbulence"] = turbulence
    polar, vector = {"speed_mps", "from_deg"} & set(values), {"north_mps", "east_mps"} & set(values)
    if polar and vector:
        raise PlanningError("[wind] takes speed_mps and from_deg, or north_mps and east_mps, not both")
    if vector:
        return WindForecast(values.get("north_mps", 0.0), values.get("east_mps", 0.0), **margins)
    if values.get("speed_mps", 0.0) > 0 and "from_deg" not in values:
        raise PlanningError("[wind] speed_mps needs from_deg (where the wind blows from, deg)")
    return WindForecast.blowing_from(values.get("speed_mps", 0.0), values.get("from_deg", 0.0), **margins)


def scenario_from_dict(data: dict, base_dir: Path) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML tables; relative field paths resolve from ``base_dir``."""
    if not isinstance(data, dict):
        raise PlanningError(f"a scenario is a table of tables, not {type(data).__name__}")
    known = {"field", "sensor", "flight", "name", "no_fly", "wind"}
    extra = set(data) - known
    if extra:
        raise PlanningError(
            f"unknown scenario table {sorted(extra)[0]!r} (known: {', '.join(sorted(known))})"
        )
    field_t, sensor_t, flight_t = data.get("field", {}), data.get("sensor", {}), data.get("flight", {})
    for table, value in (("field", field_t), ("sensor", sensor_t), ("flight", flight_t)):
        if not isinstance(value, dict):
            raise PlanningError(f"[{table}] must be a table, got {value!r}")
    unknown = set(flight_t) - set(_FLIGHT_KEYS) - {"angle_deg", "home"}
    if unknown:
        raise PlanningError(f"unknown flight setting {sorted(unknown)[0]!r}")
    path = field_t.get("path")
    if path is not None and not isinstance(path, str):
        raise PlanningError(f"field path {path!r} is not a string")
    kwargs = {k: _flight_value(k, flight_t[k]) for k in _FLIGHT_KEYS if k in flight_t}
    if "gsd_cm" in kwargs and "altitude_m" not in kwargs:
        kwargs["altitude_m"] = None
    angle = flight_t.get("angle_deg", "auto")
    if angle == "wind":
        kwargs["angle_wind"] = True
    elif angle != "auto":
        if not isinstance(angle, int | float) or isinstance(angle, bool):
            raise PlanningError(f"angle_deg {angle!r} is not 'auto', 'wind' or a number of degrees")
        kwargs["angle_deg"] = float(angle)
    if "home" in flight_t:
        home = flight_t["home"]
        if not (isinstance(home, list) and len(home) == 3):
            raise PlanningError(f"home {home!r} is not [lat, lon, alt_amsl]")
        kwargs["home"] = tuple(_number("home", v) for v in home)
    return Scenario(
        field_path=(base_dir / path) if path else None,
        sensor=_sensor(sensor_t),
        ground_altitude_m=_number("ground_altitude_m", field_t.get("ground_altitude_m", 130.0)),
        side_overlap_pct=_number("side_overlap_pct", sensor_t.get("side_overlap_pct", 10.0)),
        front_overlap_pct=_number("front_overlap_pct", sensor_t.get("front_overlap_pct", 10.0)),
        min_trigger_interval_s=_number("min_trigger_interval_s", sensor_t.get("min_trigger_interval_s", 0.0)),
        name=str(data.get("name", Path(path).stem if path else "survey")),
        no_fly=_no_fly(data.get("no_fly", [])),
        wind=_wind(data.get("wind")),
        field_name=None if field_t.get("name") is None else str(field_t["name"]),
        **kwargs,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file (see the module docstring for its tables)."""
    path = Path(path)
    try:
        data = tomllib.loads(read_input(path, "scenario file"))
    except tomllib.TOMLDecodeError as exc:
        raise PlanningError(f"scenario file {str(path)!r} is not valid TOML: {exc}") from None
    return scenario_from_dict(data, path.parent)


def missions_dir() -> Path:
    """The repository's ``missions/`` directory (next to the installed, editable ``gcs`` package)."""
    import gcs

    path = Path(gcs.__file__).resolve().parent.parent / "missions"
    if not (path / "olcenengo.toml").is_file():
        raise FileNotFoundError(
            f"no missions/olcenengo.toml next to the gcs package (looked in {path}); "
            "install cropwing editable from its repository (pip install -e .)"
        )
    return path


def default_scenario() -> Scenario:
    """The paper's scenario, ``missions/olcenengo.toml``."""
    return load_scenario(missions_dir() / "olcenengo.toml")


def with_forecast(
    scenario: Scenario, wind_ned: tuple[float, float, float] | None, turbulence: str | None = None
) -> Scenario:
    """``scenario`` planned for the wind ``wind_ned`` (m/s NED; the vertical part moves no ground
    track) and the turbulence level ``turbulence``, keeping the rest of the scenario's own forecast
    (its margins); None keeps the scenario's wind, or its turbulence."""
    if wind_ned is None and turbulence is None:
        return scenario
    forecast = scenario.wind or WindForecast(0.0, 0.0)
    if wind_ned is not None:
        forecast = replace(forecast, north_mps=float(wind_ned[0]), east_mps=float(wind_ned[1]))
    if turbulence is not None:
        forecast = replace(forecast, turbulence=turbulence)
    return replace(scenario, wind=forecast)
