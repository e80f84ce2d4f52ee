"""Survey planner benchmark: planning time and path length against plain lane orders.

Prints, for the paper's field (200 m x 150 m; target < 50 ms) and a 2 km x 1.5 km field (target < 1 s):
median and p99 planning time of ``plan_survey`` (auto angle), the same against a baseline measured in
this run (lanes at the chosen angle flown in boustrophedon order: no angle search, no ordering), and
the mission path length (transit from home + survey + way home) of the planned order against
boustrophedon (adjacent lanes) and alternate-lane
(0, 2, 4, ..., 5, 3, 1: QGC's FlyAlternateTransects, Fields2Cover's snake) orders of the same lanes,
all with the same Dubins turns. ``--json`` prints one JSON object instead.

    python benchmarks/survey_plan.py [--runs N] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

import numpy as np
import pymap3d
from shapely.geometry import Polygon

from gcs.planning import default_scenario, dubins, plan_survey
from gcs.planning import order as order_mod
from gcs.planning.lanes import lanes_at
from gcs.planning.planner import lane_states

LAT0, LON0, H0 = 45.3728333, 8.2928611, 130.0


def rectangle(width_m: float, height_m: float) -> Polygon:
    ring = []
    for e, n in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        lat, lon, _ = pymap3d.enu2geodetic(e * width_m / 2, n * height_m / 2, 0.0, LAT0, LON0, H0)
        ring.append((float(lon), float(lat)))
    return Polygon(ring)


def _times(fn, runs: int) -> list[float]:
    fn()  # warm caches and imports
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _stats(ts: list[float]) -> dict:
    return {"median_ms": 1e3 * statistics.median(ts), "p99_ms": 1e3 * float(np.percentile(ts, 99))}


def _fixed_order_length(plan, pieces: list[int]) -> float:
    """Mission length (transit in + survey + way home) of the planner's lanes flown in a given piece
    order (best directions), with the planner's own Dubins turns and start/end costs."""
    band = plan.scenario.band_m
    lanes = lanes_at(
        plan.field.polygon,
        plan.angle_deg,
        plan.lane_spacing_m,
        plan.footprint_m[0],
        band + plan.turn_radius_m,
    )
    entries, exits = lane_states(lanes, band)
    cost = dubins.lengths(exits[:, None, :], entries[None, :, :], plan.turn_radius_m)
    idx = np.arange(len(entries))
    cost[idx, idx] = cost[idx, idx ^ 1] = np.inf
    home = plan.path[0]
    start = dubins.lengths(np.array([[home[0], home[1], math.pi / 2]]), entries, plan.turn_radius_m)
    end = np.hypot(exits[:, 0] - home[0], exits[:, 1] - home[1])
    nodes = order_mod._directions(pieces, cost.tolist(), list(start), list(end))
    return order_mod.path_cost(nodes, cost, start, end) + sum(lane.length_m + 2 * band for lane in lanes)


def bench(name: str, geometry, runs: int, target_ms: float) -> dict:
    scenario = default_scenario()
    plan = plan_survey(scenario, geometry)
    full = _times(lambda: plan_survey(scenario, geometry), runs)

    def baseline():
        band = scenario.band_m
        lanes = lanes_at(plan.field.polygon, plan.angle_deg, plan.lane_spacing_m, plan.footprint_m[0], band)
        entries, exits = lane_states(lanes, band)
        for k in range(len(lanes) - 1):
            node_a, node_b = 2 * k + (k % 2), 2 * (k + 1) + ((k + 1) % 2)
            dubins.shortest(exits[node_a], entries[node_b], plan.turn_radius_m).sample(2.0)

    base = _times(baseline, runs)
    n = len(plan.lanes)
    total = plan.summary["path_length_m"]["total"]
    bous = _fixed_order_length(plan, list(range(n)))
    alternate = _fixed_order_length(plan, list(range(0, n, 2)) + list(range(n - 1 - (n % 2 == 1), 0, -2)))
    s_full, s_base = _stats(full), _stats(base)
    return {
        "field": name,
        "lanes": n,
        "runs": runs,
        "target_ms": target_ms,
        "plan": s_full,
        "baseline_boustrophedon_only": s_base,
        "time_ratio_vs_baseline": s_full["median_ms"] / s_base["median_ms"],
        "time_ratio_vs_target": s_full["median_ms"] / target_ms,
        "mission_path_m": {
            "planned": total,
            "boustrophedon": round(bous, 1),
            "alternate": round(alternate, 1),
        },
        "path_ratio_vs_boustrophedon": total / bous,
        "path_ratio_vs_alternate": total / alternate,
    }


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=30)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    results = [
        bench("olcenengo 200x150 m", None, args.runs, 50.0),
        bench("2000x1500 m", rectangle(2000.0, 1500.0), max(3, args.runs // 5), 1000.0),
    ]
    if args.json:
        print(json.dumps({"results": results}))
        return 0
    for r in results:
        print(f"{r['field']}: {r['lanes']} lanes, {r['runs']} runs")
        print(
            f"  plan_survey     median {r['plan']['median_ms']:8.1f} ms   "
            f"p99 {r['plan']['p99_ms']:8.1f} ms   target {r['target_ms']:.0f} ms "
            f"(ratio {r['time_ratio_vs_target']:.2f})"
        )
        print(
            f"  baseline        median {r['baseline_boustrophedon_only']['median_ms']:8.1f} ms   p99 "
            f"{r['baseline_boustrophedon_only']['p99_ms']:8.1f} ms   (plan/baseline "
            f"{r['time_ratio_vs_baseline']:.1f}x)"
        )
        pm = r["mission_path_m"]
        print(
            f"  mission path    planned {pm['planned']:.0f} m   "
            f"boustrophedon {pm['boustrophedon']:.0f} m "
            f"(ratio {r['path_ratio_vs_boustrophedon']:.3f})   alternate {pm['alternate']:.0f} m "
            f"(ratio {r['path_ratio_vs_alternate']:.3f})"
        )
    return 0 if all(math.isfinite(r["plan"]["median_ms"]) for r in results) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
