"""A plan one battery cannot fly, split into sorties that each can (pure).

The flown lanes are cut in their flown order at lane ends into runs; each run is a mission of its
own (:func:`gcs.planning.planner.plan_lanes`): from the start over home to its first lane, its lanes
with the plan's turns between them, home at the end (RTL), and with NAV_TAKEOFF the climb. Every lane
is in exactly one sortie. The cuts are the fewest sorties that each fit the usable battery (or the
count asked for), balanced so that the hungriest sortie needs as little as it can.

A run's energy is the sum of its pieces (:mod:`gcs.planning.energy`): the transit from the start to
its first lane, each lane with its lead-in and run-out, the turns between its lanes and the way home
from its last one; the pieces are costed once and every cut is weighed from those sums.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs.planning import dubins
from gcs.planning.energy import Aircraft, EnergyEstimate, path_estimate, plan_estimate, plan_wind_ne
from gcs.planning.errors import PlanningError
from gcs.planning.planner import SurveyPlan, lane_states, plan_lanes

#: the step (m) a turn is sampled at, as the planner samples the flown path
SAMPLE_STEP_M = 2.0


def run_energy_wh(plan: SurveyPlan, aircraft: Aircraft) -> np.ndarray:
    """(n + 1, n + 1) array: entry [i, j] the energy (Wh) of the sortie flying lanes i to j - 1 of
    the plan's n flown lanes; inf where j <= i."""
    layout = plan.layout
    if layout is None:
        raise PlanningError("this plan keeps no lane layout (plan it with plan_survey)")
    s = plan.scenario
    lanes = plan.lanes
    entries, exits = lane_states(lanes, layout.lead_in_m, layout.run_out_m)
    entries, exits = entries[0::2], exits[0::2]  # node 2i: lane i in its own (flown) direction
    home = np.asarray(plan.field.to_enu(plan.home[0], plan.home[1]), float)
    radius = plan.turn_radius_m

    def wh(points, heading=None, climb=0.0, end_heading=None) -> float:
        return path_estimate(
            points,
            aircraft,
            s.airspeed_mps,
            radius,
            s.max_bank_deg,
            plan_wind_ne(plan),
            start_heading_rad=heading,
            climb_m=climb,
            end_heading_rad=end_heading,
        ).energy_wh

    climb = plan.coverage.altitude_m if s.takeoff else 0.0
    start = layout.start_state
    # each cut carries its heading at both sides, so the pieces sum to the whole path's estimate
    transit = [
        wh(dubins.shortest(start, e, radius).sample(SAMPLE_STEP_M), start[2], climb, e[2]) for e in entries
    ]
    body = [
        wh(np.array([e[:2], lane.start, lane.end, x[:2]]))
        for lane, e, x in zip(lanes, entries, exits, strict=True)
    ]
    turns = [
        wh(dubins.shortest(x, e, radius).sample(SAMPLE_STEP_M), x[2], end_heading=e[2])
        for x, e in zip(exits[:-1], entries[1:], strict=True)
    ]
    back = [wh(np.array([x[:2], home]), x[2]) for x in exits]
    # lanes i..j-1 = transit[i] + sum(body[i:j]) + sum(turns[i:j-1]) + back[j-1]
    n = len(lanes)
    body_sum = np.concatenate([[0.0], np.cumsum(body)])
    turn_sum = np.concatenate([[0.0], np.cumsum(turns)])
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    valid = j > i
    ii, jj = np.where(valid, i, 0), np.where(valid, j, 1)
    run = (
        np.asarray(transit + [0.0])[ii]
        + body_sum[jj]
        - body_sum[ii]
        + turn_sum[jj - 1]
        - turn_sum[ii]
        + np.asarray(back)[jj - 1]
    )
    return np.where(valid, run, np.inf)


def fewest_sorties(run_wh: np.ndarray, usable_wh: float) -> int:
    """The fewest runs of consecutive lanes, each within ``usable_wh``, that fly every lane."""
    n = run_wh.shape[0] - 1
    count = np.full(n + 1, np.inf)
    count[0] = 0.0
    fits = run_wh <= usable_wh
    for j in range(1, n + 1):
        count[j] = 1.0 + np.min(np.where(fits[:j, j], count[:j], np.inf))
    return int(count[n]) if math.isfinite(count[n]) else 0


def balanced_cuts(run_wh: np.ndarray, sorties: int) -> list[tuple[int, int]]:
    """``sorties`` runs (first, stop) of consecutive lanes covering all of them in order, cut so the
    largest run's energy is the least it can be."""
    n = run_wh.shape[0] - 1
    if not 1 <= sorties <= n:
        raise PlanningError(f"{sorties} sorties for {n} lanes: each sortie flies one lane or more (1 to {n})")
    # worst[c, j]: the least largest run energy flying lanes 0..j-1 in c runs
    worst = np.full((sorties + 1, n + 1), np.inf)
    worst[0, 0] = 0.0
    choice = np.zeros((sorties + 1, n + 1), dtype=int)
    for c in range(1, sorties + 1):
        candidates = np.maximum(worst[c - 1][:, None], run_wh)  # [i, j]: runs to i, then i..j-1
        choice[c] = np.argmin(candidates, axis=0)
        worst[c] = candidates[choice[c], np.arange(n + 1)]
    cuts, stop = [], n
    for c in range(sorties, 0, -1):
        first = int(choice[c, stop])
        cuts.append((first, stop))
        stop = first
    return cuts[::-1]


@dataclass(frozen=True)
class Sortie:
    """One sortie of a split plan: flown lanes ``first`` to ``stop - 1`` (0-based, flown order), its
    own mission (a :class:`SurveyPlan`) and its estimate."""

    first: int
    stop: int
    plan: SurveyPlan
    estimate: EnergyEstimate


def split(plan: SurveyPlan, aircraft: Aircraft, sorties: int | None = None) -> list[Sortie]:
    """The plan's sorties in flown order: the fewest that each fit the usable battery (``sorties``
    None), or that many. One sortie is the plan itself.

    PlanningError when a lane alone, flown from home and back, needs more than the usable battery,
    when ``sorties`` is fewer than the fewest that fit, or when the plan does not end with RTL.
    """
    if plan.scenario.end != "rtl":
        raise PlanningError(f"sorties return home: plan them with --end rtl, not {plan.scenario.end!r}")
    run = run_energy_wh(plan, aircraft)
    fewest = fewest_sorties(run, aircraft.usable_wh)
    if fewest == 0:
        worst = int(np.argmax(np.diagonal(run, offset=1)))
        raise PlanningError(
            f"lane {worst + 1} alone, from home and back, needs {run[worst, worst + 1]:.1f} Wh, more "
            f"than the {aircraft.usable_wh:.1f} Wh usable of one battery: no split into sorties fits"
        )
    count = fewest if sorties is None else sorties
    if count < fewest:
        raise PlanningError(
            f"{count} sorties are too few: for each to fit in {aircraft.usable_wh:.1f} Wh usable the "
            f"lanes need at least {fewest}"
        )
    if count == 1:
        return [Sortie(0, len(plan.lanes), plan, plan_estimate(plan, aircraft))]
    out = []
    for first, stop in balanced_cuts(run, count):
        sortie = plan_lanes(plan, first, stop)
        out.append(Sortie(first, stop, sortie, plan_estimate(sortie, aircraft)))
    return out
