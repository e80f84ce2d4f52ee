"""``cropwing plan``: plan a survey and write .plan, .waypoints and .geojson into ``--out``."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from gcs.planning import energy
from gcs.planning import wind as wind_mod
from gcs.planning.errors import PlanningError
from gcs.planning.field_files import file_stems, read_fields, select
from gcs.planning.formats import write_files
from gcs.planning.outputs import output_files
from gcs.planning.planner import SurveyPlan, plan_survey
from gcs.planning.scenario import default_scenario, load_scenario, with_forecast
from gcs.planning.sorties import Sortie, split

DEFAULT_OUT = Path("out") / "plan"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # bad arguments are bad input: status 2 with one line
        self.exit(2, f"cropwing plan: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cropwing plan",
        description=(
            "Plan a fixed-wing snake survey over a field polygon. With no FIELD and no --scenario it plans "
            "the paper's field (missions/olcenengo.geojson with missions/olcenengo.toml). Writes "
            "NAME.plan (QGC), NAME.waypoints (QGC WPL 110) and NAME.geojson into --out. A file with "
            "several fields needs --field or --all."
        ),
    )
    p.add_argument(
        "field",
        nargs="?",
        help="field file: .shp (any CRS, with .prj), .gpkg, .geojson, .kml, ISOXML TASKDATA.XML or "
        ".zip, .wkt or a QGC .plan survey",
    )
    pick = p.add_mutually_exclusive_group()
    pick.add_argument(
        "--field",
        dest="field_name",
        metavar="NAME",
        help="the field to plan in a file of several: its name, an attribute value, or KEY=VALUE",
    )
    pick.add_argument(
        "--all", action="store_true", help="plan every field of the file, one output set each, named after it"
    )
    p.add_argument("--scenario", help="scenario TOML (default: missions/olcenengo.toml)")
    alt = p.add_mutually_exclusive_group()
    alt.add_argument("--gsd", type=float, metavar="CM", help="target GSD in cm/px (camera sensors)")
    alt.add_argument("--alt", type=float, metavar="M", help="flight altitude above home (m)")
    p.add_argument(
        "--angle",
        metavar="DEG|auto|wind",
        help="lane bearing in degrees clockwise from north, auto (weighs the wind forecast), or wind "
        "(lanes along the forecast wind)",
    )
    p.add_argument(
        "--wind",
        metavar="N,E,D|M/S",
        help="wind forecast, m/s NED the way the air moves, as `cropwing fly --wind` (negative: "
        "--wind=-4,2,0): turns, lead-in, lane spacing for the crab, trigger distance and bearing are "
        "planned for it; or a speed alone, which sizes the turns only",
    )
    p.add_argument(
        "--wind-margins",
        metavar="M/S,DEG",
        help="forecast error the plan survives: speed and direction either side "
        f"(default {wind_mod.SPEED_MARGIN_MPS:g},{wind_mod.DIRECTION_MARGIN_DEG:g})",
    )
    p.add_argument(
        "--turbulence",
        choices=tuple(wind_mod.GUST_TRIGGER_DIVISOR),
        help="turbulence forecast, as `cropwing fly --turbulence`: light and moderate halve the trigger "
        "distance and severe takes a third (gusts tilt the body-fixed camera at the shots); default the "
        "scenario's [wind] turbulence, or none",
    )
    p.add_argument(
        "--home", metavar="LAT,LON,ALT", help="home (deg, deg, m AMSL); default: field's SW corner"
    )
    p.add_argument(
        "--entry", choices=("auto", "sw", "se", "nw", "ne"), help="corner to start the survey from"
    )
    p.add_argument("--takeoff", action="store_true", help="start the mission with NAV_TAKEOFF")
    p.add_argument(
        "--end", choices=("rtl", "loiter"), help="finish with RTL (default) or loiter over the field"
    )
    p.add_argument(
        "--repair", action="store_true", help="repair a self-intersecting polygon instead of refusing"
    )
    p.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default: ./{DEFAULT_OUT})"
    )
    p.add_argument(
        "--fence",
        action="store_true",
        help="also write a geofence of the field and the flown path plus the turn margin, home inside: "
        "NAME.fence (QGC WPL 110 fence items: MAVProxy `fence load`, `cropwing fence upload`) and the "
        ".plan's geoFence section",
    )
    p.add_argument(
        "--fence-margin",
        type=float,
        metavar="M",
        help="with --fence: the margin (m; default the turn radius)",
    )
    p.add_argument(
        "--airframe",
        choices=sorted(energy.AIRCRAFT),
        default=energy.DEFAULT_AIRFRAME,
        help="whose electrical figures the energy estimate uses (default %(default)s)",
    )
    p.add_argument(
        "--battery-wh",
        type=float,
        metavar="WH",
        help=f"battery energy when full (Wh; default {energy.MH850.battery_wh:g} for the MH850)",
    )
    p.add_argument(
        "--cruise-power-w",
        type=float,
        metavar="W",
        help="electrical power in level flight at the airframe's cruise airspeed (W; default "
        f"{energy.MH850.cruise_power_w:g} for the MH850 at {energy.MH850.cruise_airspeed_mps:g} m/s)",
    )
    p.add_argument(
        "--reserve",
        type=float,
        metavar="FRACTION",
        help=f"part of the battery left at landing, in [0, 1) (default {energy.MH850.reserve:g})",
    )
    p.add_argument(
        "--sorties",
        metavar="auto|N",
        help="split the lanes, in flown order, into sorties that each fit one battery and return home: "
        "auto for the fewest, or N; written as NAME_1.plan, NAME_2.plan, ... (and .waypoints, .geojson)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object on stdout")
    return p


def _aircraft(args) -> energy.Aircraft:
    return energy.aircraft(args.airframe, args.battery_wh, args.cruise_power_w, args.reserve)


def _sortie_count(text: str | None) -> int | None:
    """``--sorties``: None without it, 0 for auto (the fewest that fit), else the count asked for."""
    if text is None:
        return None
    if text == "auto":
        return 0
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise PlanningError(f"--sorties {text!r} is not 'auto' or a number of sorties (1 or more)")
    return count


def _overrides(args) -> dict:
    out: dict = {}
    if args.gsd is not None:
        out.update(gsd_cm=args.gsd, altitude_m=None)
    if args.alt is not None:
        out.update(altitude_m=args.alt, gsd_cm=None)
    if args.angle is not None:
        if args.angle == "auto":
            out["angle_deg"] = None
        elif args.angle == "wind":
            out["angle_wind"] = True
        else:
            try:
                out["angle_deg"] = float(args.angle)
            except ValueError:
                raise PlanningError(
                    f"--angle {args.angle!r} is not 'auto', 'wind' or a number of degrees"
                ) from None
    if args.wind is not None:
        out.update(_wind(args.wind, args.wind_margins))
    elif args.wind_margins is not None:
        raise PlanningError("--wind-margins needs a wind forecast (--wind N,E,D)")
    if args.home is not None:
        try:
            lat, lon, h = (float(v) for v in args.home.split(","))
        except ValueError:
            raise PlanningError(f"--home {args.home!r} is not LAT,LON,ALT") from None
        out["home"] = (lat, lon, h)
    for name in ("entry", "end"):
        if getattr(args, name) is not None:
            out[name] = getattr(args, name)
    if args.takeoff:
        out["takeoff"] = True
    if args.repair:
        out["repair"] = True
    if args.field is not None:
        out.update(field_path=Path(args.field), name=Path(args.field).stem)
    return out


def _wind(text: str, margins_text: str | None) -> dict:
    """Scenario overrides for ``--wind`` (N,E,D forecast or a speed) and ``--wind-margins``."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise PlanningError(f"--wind {text} is not N,E,D in m/s or a wind speed") from None
    if not all(math.isfinite(v) for v in values) or len(values) not in (1, 3):
        raise PlanningError(f"--wind {text} is not N,E,D in m/s or a wind speed")
    if len(values) == 1:
        if values[0] < 0:
            raise PlanningError(f"--wind {values[0]!r} must be a wind speed of 0 m/s or more")
        if margins_text is not None:
            raise PlanningError("--wind-margins needs a wind forecast with a direction (--wind N,E,D)")
        return {"max_wind_mps": values[0]}
    margins = {}
    if margins_text is not None:
        try:
            speed, direction = (float(v) for v in margins_text.split(","))
        except ValueError:
            raise PlanningError(f"--wind-margins {margins_text!r} is not M/S,DEG") from None
        margins = {"speed_margin_mps": speed, "direction_margin_deg": direction}
    # the vertical component moves no ground track: the plan needs the horizontal wind only
    return {"wind": wind_mod.WindForecast(values[0], values[1], **margins)}


def _human(summary: dict, files: list[Path], more: Sequence[str] = ()) -> str:
    pl = summary["path_length_m"]
    lines = [
        f"{summary['lanes']} lanes at {summary['lane_spacing_m']:g} m, "
        f"bearing {summary['lane_bearing_deg']:g} deg, "
        f"altitude {summary['altitude_m']:g} m, coverage {summary['coverage_pct']:g} %",
        f"path {pl['survey']:.0f} m survey + {pl['transit']:.0f} m in + {pl['return']:.0f} m home, "
        f"about {summary['estimated_time_s']['total']:.0f} s; {summary['photos']} photos every "
        f"{summary['trigger']['distance_m']:g} m; turn radius {summary['turns']['radius_m']:.1f} m",
        *_wind_line(summary.get("wind")),
        *more,
        *[f"wrote {f}" for f in files],
    ]
    return "\n".join(lines)


def _wind_line(wind: dict | None) -> list[str]:
    if wind is None:
        return []
    f = wind["forecast"]
    return [
        f"planned for wind {f['speed_mps']:g} m/s from {f['from_deg']:g} deg "
        f"(+{f['speed_margin_mps']:g} m/s, +-{f['direction_margin_deg']:g} deg): "
        f"crab up to {max(wind['crab_deg']):g} deg, lead-in "
        f"{wind['lead_in_m']:g} m, fastest ground speed {wind['max_ground_speed_mps']:g} m/s"
    ]


def _plans(scenario, args) -> list[tuple[str | None, str, SurveyPlan]]:
    """(field name or None, output file stem, plan) for each field to plan."""
    if not (args.all or args.field_name):
        return [(None, scenario.name, plan_survey(scenario))]
    if scenario.field_path is None:
        raise PlanningError("--field and --all need a field file (FIELD or the scenario's [field] path)")
    records = read_fields(scenario.field_path)
    if not args.all:
        records = [select(records, scenario.field_path, args.field_name)]
    out = []
    for record, stem in zip(records, file_stems(records), strict=True):
        plan = plan_survey(dataclasses.replace(scenario, name=stem), record.geometry, record.no_fly)
        out.append((record.name, stem, plan))
    return out


@dataclass
class _Planned:
    """One field's plan, its energy estimate, its sorties (None unless --sorties) and its outputs:
    (mission, {path: text}) per mission written, the plan itself or each of its sorties."""

    name: str | None
    plan: SurveyPlan
    estimate: energy.EnergyEstimate
    sorties: list[Sortie] | None
    outputs: list[tuple[SurveyPlan, dict[Path, str]]]

    @property
    def files(self) -> dict[Path, str]:
        return {path: text for _, each in self.outputs for path, text in each.items()}

    @property
    def is_split(self) -> bool:
        return self.sorties is not None and len(self.sorties) > 1

    def energy_warnings(self) -> list[str]:
        e = self.estimate
        if e.fits or self.is_split:
            return []
        return [
            f"the mission needs {e.energy_wh:.1f} Wh, more than the {e.usable_wh:.1f} Wh usable of one "
            f"battery ({100.0 * e.fraction_of_usable:.0f} %): fly it in sorties (--sorties auto)"
        ]


def _planned(
    name, stem: str, plan: SurveyPlan, craft: energy.Aircraft, count: int | None, out_dir
) -> _Planned:
    estimate = energy.plan_estimate(plan, craft)
    sorties = None if count is None else split(plan, craft, count or None)
    if sorties is not None and len(sorties) > 1:
        outputs = [(s.plan, output_files(s.plan, out_dir, f"{stem}_{k}")) for k, s in enumerate(sorties, 1)]
    else:
        outputs = [(plan, output_files(plan, out_dir, stem))]
    return _Planned(name, plan, estimate, sorties, outputs)


def _sortie_lines(each: _Planned) -> list[str]:
    if each.sorties is None:
        return []
    if not each.is_split:
        return ["one sortie: the mission fits one battery"]
    lanes = len(each.plan.lanes)
    lines = [f"split into {len(each.sorties)} sorties, each from home and back home:"]
    for k, ((_, files), s) in enumerate(zip(each.outputs, each.sorties, strict=True), 1):
        e = s.estimate
        lines.append(
            f"  sortie {k}: lanes {s.first + 1}-{s.stop} of {lanes}, {e.energy_wh:.1f} Wh "
            f"({100.0 * e.fraction_of_usable:.0f} %), flight {e.time_s / 60.0:.1f} min -> "
            + ", ".join(path.name for path in files)
        )
    return lines


def _sortie_summaries(each: _Planned) -> list[dict] | None:
    if each.sorties is None:
        return None
    out = []
    for k, ((_, files), s) in enumerate(zip(each.outputs, each.sorties, strict=True), 1):
        summary = s.plan.summary
        out.append(
            {
                "sortie": k,
                "first_lane": s.first + 1,
                "last_lane": s.stop,
                "lanes": s.stop - s.first,
                "photos": summary["photos"],
                "items": summary["items"],
                "path_length_m": summary["path_length_m"],
                "estimated_time_s": summary["estimated_time_s"],
                "energy": s.estimate.as_dict(),
                "files": [str(f) for f in files],
            }
        )
    return out


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        base = load_scenario(args.scenario) if args.scenario else default_scenario()
        scenario = with_forecast(dataclasses.replace(base, **_overrides(args)), None, args.turbulence)
        craft = _aircraft(args)
        count = _sortie_count(args.sorties)
        planned = [
            _planned(name, stem, plan, craft, count, args.out) for name, stem, plan in _plans(scenario, args)
        ]
        if args.fence:
            from gcs.planning.fence import add_fence

            for each in planned:
                each.outputs = [(pl, add_fence(files, pl, args.fence_margin)) for pl, files in each.outputs]
        elif args.fence_margin is not None:
            raise PlanningError("--fence-margin needs --fence")
        files: dict[Path, str] = {}
        for each in planned:
            for path, text in each.files.items():
                if path in files:
                    raise PlanningError(f"two outputs would be written to {str(path)!r}")
                files[path] = text
        source = scenario.field_path.resolve() if scenario.field_path else None
        if source is not None and any(path.resolve() == source for path in files):
            raise PlanningError(f"--out {str(args.out)!r} would overwrite the field file {str(source)!r}")
        write_files(files)
    except PlanningError as exc:
        print(f"cropwing plan: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, OSError) as exc:
        print(f"cropwing plan: failed: {exc}", file=sys.stderr)
        return 1
    summaries = []
    for each in planned:
        plan = each.plan
        where = "" if each.name is None else f" (field {each.name!r})"
        more_warnings = each.energy_warnings()
        for warning in [*plan.warnings, *more_warnings]:
            print(f"cropwing plan: warning{where}: {warning}", file=sys.stderr)
        summary = dict(plan.summary, files=[str(f) for f in each.files], energy=each.estimate.as_dict())
        if more_warnings:
            summary["warnings"] = [*plan.summary["warnings"], *more_warnings]
        sorties = _sortie_summaries(each)
        if sorties is not None:
            summary["sorties"] = sorties
        summaries.append(summary if each.name is None else {"name": each.name, **summary})
        if not args.json:
            head = [] if each.name is None else [f"field {each.name!r}:"]
            more = [each.estimate.line(), *_sortie_lines(each)]
            print("\n".join([*head, _human(plan.summary, list(each.files), more)]), file=sys.stderr)
    if args.json:
        print(json.dumps({"fields": summaries} if args.all else summaries[0]))
    return 0
