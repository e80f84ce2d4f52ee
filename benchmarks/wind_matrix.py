"""The survey in wind: the paper's field flown in-process (gcs.runner.in_process) by each controller in
steady wind from several directions with Dryden turbulence, and the figures issue 10 asks for.

    .venv/bin/python benchmarks/wind_matrix.py        # 0/3/5/8 m/s x 8 directions x 3 turbulences
    .venv/bin/python benchmarks/wind_matrix.py --speeds 0,5,8 --directions 0,90,180,270 \\
        --turbulence light --controllers trmpc,lqr,pid --jobs 2 --set GUID_LAW=1 --json

Wind directions are where the wind blows FROM (deg true, as a forecast gives it); the plant takes the
NED vector the air moves to. A speed of 0 is flown once (no direction). The field is planned for the
wind flown (``--plan flown``, the default, as `cropwing fly --wind` does), for still air (``--plan
calm``), or for a forecast that is off (``--forecast-error 2,30``: the plan assumes a wind that much
weaker and from that many degrees clockwise of the one flown); a .plan given as target is flown as it
is. Per
case it prints: completed, crashed, coverage (%), lane CTE RMS and max (m), height error max and the
largest height lost below the start (m), flight time against the plan's estimate, the largest roll in
the turns between lanes against the bank the plan assumed, and the high-passed (2 s window)
differential elevon in those turns against on the lanes (RMS, deg, and their ratio; the ratio over
everything off the lanes, the transit from the start and the way home included, in brackets).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs import mission_source  # noqa: E402
from gcs.inputs import parameter_settings  # noqa: E402
from gcs.report import analyse, extract  # noqa: E402
from gcs.runner.crash import find_crash  # noqa: E402
from gcs.runner.hil import budget_s  # noqa: E402
from gcs.runner.in_process import fly_in_process  # noqa: E402
from gcs.runner.settings import Settings  # noqa: E402

#: the high-pass window (s) of the differential elevon figure
HP_WINDOW_S = 2.0


def wind_ned(speed_mps: float, from_deg: float) -> tuple[float, float, float]:
    """NED vector (m/s, where the air moves to) of a wind of ``speed_mps`` blowing from ``from_deg``."""
    to = math.radians(from_deg + 180.0)
    return (round(speed_mps * math.cos(to), 6), round(speed_mps * math.sin(to), 6), 0.0)


def _moving_average(x: np.ndarray, n: int) -> np.ndarray:
    if n < 2 or len(x) < n:
        return np.full_like(x, x.mean() if len(x) else 0.0)
    kernel = np.ones(n) / n
    return np.convolve(np.pad(x, (n // 2, n - 1 - n // 2), mode="edge"), kernel, mode="valid")


def turn_figures(flight, an) -> dict:
    """Largest roll (deg) in the turns, and the RMS (deg) of the high-passed differential elevon
    (right - left) / 2 in the turns and on the lanes, from the flight's telemetry and its analysis.

    The turns are the legs between one lane and the next (after the first lane starts and before
    the last one ends); the transit from the start state to the first lane and the way home are not
    turns of the survey (the transit begins from wherever the aircraft is, with its capture). The
    same two figures over everything off the lanes, transit and way home included, are given as
    ``*_offlane``."""
    act, att = flight.actuators, flight.attitude
    none = {
        "turn_roll_max_deg": None,
        "diff_elevon_hp_rms_turn_deg": None,
        "diff_elevon_hp_rms_lane_deg": None,
        "turn_roll_max_offlane_deg": None,
        "diff_elevon_hp_rms_offlane_deg": None,
    }
    if not len(act["t"]) or not len(an.t) or not an.on_lane.any():
        return none
    lane_at = lambda t: an.on_lane[np.clip(np.searchsorted(an.t, t), 0, len(an.t) - 1)]  # noqa: E731
    lanes = np.flatnonzero(an.on_lane)
    survey = (an.t[lanes[0]], an.t[lanes[-1]])
    between = lambda t: (t >= survey[0]) & (t <= survey[1])  # noqa: E731
    flown = lambda t: (t >= an.t[0]) & (t <= an.t[-1])  # noqa: E731
    t_att = att["t"]
    roll = np.abs(np.degrees(att["roll"]))
    off_att = ~lane_at(t_att)
    t = act["t"]
    diff = np.degrees(0.5 * (act["right"] - act["left"]))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.05
    hp = diff - _moving_average(diff, max(2, round(HP_WINDOW_S / dt)))
    off = ~lane_at(t)
    rms = lambda m: float(np.sqrt(np.mean(hp[m] ** 2))) if m.any() else None  # noqa: E731
    top = lambda m: round(float(roll[m].max()), 2) if m.any() else None  # noqa: E731
    return {
        "turn_roll_max_deg": top(off_att & between(t_att)),
        "diff_elevon_hp_rms_turn_deg": rms(off & between(t)),
        "diff_elevon_hp_rms_lane_deg": rms(~off & flown(t)),
        "turn_roll_max_offlane_deg": top(off_att & flown(t_att)),
        "diff_elevon_hp_rms_offlane_deg": rms(off & flown(t)),
    }


def fly_case(case: dict) -> dict:
    """One flight of the matrix: ``case`` has controller, speed, from_deg, turbulence, seed, params and
    target (a field or mission file; None = the paper's field)."""
    s = Settings(
        target=None,
        scenario=None,
        airframe="mh850",
        controller=case["controller"],
        variant=None,
        backend=None,
        weights=None,
        wind=wind_ned(case["speed"], case["from_deg"]),
        turbulence=case["turbulence"],
        disturbance="paper",
        spread=0.1,
        seed=case["seed"],
        speed=None,
        out=Path("."),
        timeout_s=3600.0,
        json=True,
    )
    s = replace(s, params=dict(case.get("params", {})))
    source = mission_source.load(case.get("target"), None, None, case.get("plan_wind"), s.plan_turbulence())
    t0 = time.monotonic()
    sil = fly_in_process(s, source.items, budget_s(source.estimated_time_s))
    wall = time.monotonic() - t0
    flight = extract(sil.messages)
    an = analyse(flight, source.survey)
    summary = an.summary
    height = np.asarray(sil.alt) - source.home[2] if source.home else np.asarray(sil.alt)
    crash = find_crash(sil.messages)
    planned = source.estimated_time_s
    return {
        **case,
        "completed": bool(sil.complete),
        "crashed": crash is not None,
        "coverage_pct": summary["coverage_pct"],
        "cte_lane_rms_m": summary["cte_lane_rms_m"],
        "cte_lane_max_m": summary["cte_lane_max_m"],
        "err_h_max_m": summary["err_h_max_m"],
        "height_lost_max_m": round(float(height[0] - height.min()), 2) if len(height) else None,
        "flight_time_s": summary["flight_time_s"],
        "time_vs_plan": round(summary["flight_time_s"] / planned, 3) if summary["flight_time_s"] else None,
        "planned_bank_deg": source.summary.get("turns", {}).get("max_bank_deg"),
        **turn_figures(flight, an),
        "wall_s": round(wall, 1),
    }


def plan_wind(args, speed: float, from_deg: float) -> tuple[float, float, float]:
    """The wind (m/s NED) the field is planned for in a case flown in ``speed`` from ``from_deg``."""
    if args.plan == "calm" or speed == 0:
        return (0.0, 0.0, 0.0)
    dspeed, ddeg = (float(v) for v in args.forecast_error.split(","))
    return wind_ned(max(0.0, speed - dspeed), from_deg + ddeg)


def cases(args) -> list[dict]:
    params = parameter_settings(args.set)
    out = []
    for controller in args.controllers.split(","):
        for speed in (float(v) for v in args.speeds.split(",")):
            directions = [0.0] if speed == 0 else [float(v) for v in args.directions.split(",")]
            for from_deg in directions:
                for turbulence in args.turbulence.split(","):
                    out.append(
                        {
                            "controller": controller,
                            "speed": speed,
                            "from_deg": from_deg,
                            "turbulence": turbulence,
                            "seed": args.seed,
                            "params": params,
                            "target": args.target,
                            "plan_wind": plan_wind(args, speed, from_deg),
                        }
                    )
    return out


def _fmt(v, spec=".2f") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return format(v, spec) if isinstance(v, float) else str(v)


def hp_ratio(row: dict, where: str) -> float | None:
    """High-passed differential elevon RMS ``where`` ("turn" or "offlane") over that on the lanes."""
    lane, there = row["diff_elevon_hp_rms_lane_deg"], row[f"diff_elevon_hp_rms_{where}_deg"]
    return there / lane if lane and there is not None else None


def print_table(rows: list[dict]) -> None:
    head = (
        "ctrl   W m/s from  turb      done crash cov%   CTErms CTEmax dHmax  lost  t/plan "
        "roll_turn/plan  dElevHP turn/lane (ratio) [off-lane ratio]"
    )
    print(head)
    for r in rows:
        ratio, offlane = (hp_ratio(r, where) for where in ("turn", "offlane"))
        print(
            f"{r['controller']:<6} {r['speed']:>4.0f} {r['from_deg']:>5.0f}  {r['turbulence']:<9} "
            f"{_fmt(r['completed']):<4} {_fmt(r['crashed']):<5} {_fmt(r['coverage_pct'], '.1f'):>5} "
            f"{_fmt(r['cte_lane_rms_m']):>7} {_fmt(r['cte_lane_max_m'], '.1f'):>6} "
            f"{_fmt(r['err_h_max_m'], '.1f'):>5} {_fmt(r['height_lost_max_m'], '.1f'):>5} "
            f"{_fmt(r['time_vs_plan']):>6} "
            f"{_fmt(r['turn_roll_max_deg'], '.1f'):>7}/{_fmt(r['planned_bank_deg'], '.0f'):<6} "
            f"{_fmt(r['diff_elevon_hp_rms_turn_deg']):>6}/{_fmt(r['diff_elevon_hp_rms_lane_deg'])} "
            f"(x{_fmt(ratio, '.1f')}) [x{_fmt(offlane, '.1f')}]"
        )


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "target",
        nargs="?",
        help="field or .plan/.waypoints to fly (default: the paper's field, planned in still air)",
    )
    p.add_argument("--speeds", default="0,3,5,8", help="wind speeds, m/s (comma-separated)")
    p.add_argument("--directions", default="0,45,90,135,180,225,270,315", help="from, deg true")
    p.add_argument(
        "--turbulence", default="none,light,moderate", help="none|light|moderate (comma-separated)"
    )
    p.add_argument("--controllers", default="trmpc,lqr,pid", help="controllers (comma-separated)")
    p.add_argument(
        "--plan",
        choices=("flown", "calm"),
        default="flown",
        help="plan the field for the wind flown or still air",
    )
    p.add_argument(
        "--forecast-error",
        default="0,0",
        metavar="M/S,DEG",
        help="the plan assumes the wind flown this much weaker and turned this far clockwise (default 0,0)",
    )
    p.add_argument("--seed", type=int, default=1, help="seed of every flight")
    p.add_argument("--jobs", type=int, default=1, help="worker processes")
    p.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="autopilot parameter (repeatable)"
    )
    p.add_argument("--json", action="store_true", help="print the rows as one JSON object too")
    args = p.parse_args(argv)
    todo = cases(args)
    t0 = time.monotonic()
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(fly_case, todo))
    else:
        rows = [fly_case(c) for c in todo]
    print_table(rows)
    print(f"{len(rows)} flights in {time.monotonic() - t0:.0f} s wall")
    if args.json:
        print(json.dumps({"rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
