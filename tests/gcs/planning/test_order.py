"""Lane order: exact Held-Karp for small problems, heuristic close to it, racetrack beats neighbours."""

import numpy as np
import pytest

from gcs.planning import dubins
from gcs.planning import order as order_mod
from gcs.planning.lanes import Lane
from gcs.planning.planner import lane_states, turn_radius_m

R = turn_radius_m(13.5, 0.0, 30.0)


def _problem(n, spacing=20.0, length=300.0, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    lanes = [
        Lane(
            k,
            (float(rng.uniform(-jitter, jitter)), spacing * k),
            (length + float(rng.uniform(-jitter, jitter)), spacing * k),
        )
        for k in range(n)
    ]
    entries, exits = lane_states(lanes, 10.0)
    cost = dubins.lengths(exits[:, None, :], entries[None, :, :], R)
    idx = np.arange(2 * n)
    cost[idx, idx] = cost[idx, idx ^ 1] = np.inf
    return cost, np.zeros(2 * n)


def _brute(cost, zero, n):
    import itertools

    best = np.inf
    c = cost.tolist()
    for perm in itertools.permutations(range(n)):
        nodes = order_mod._directions(list(perm), c, list(zero), list(zero))
        best = min(best, order_mod.path_cost(nodes, cost, zero, zero))
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_held_karp_equals_brute_force(seed):
    cost, zero = _problem(6, jitter=40.0, seed=seed)
    nodes = order_mod.order(cost, zero, zero)
    assert sorted(k // 2 for k in nodes) == list(range(6))
    assert order_mod.path_cost(nodes, cost, zero, zero) == pytest.approx(_brute(cost, zero, 6))


@pytest.mark.parametrize("n, seed", [(11, 0), (12, 1), (12, 2)])
def test_heuristic_is_within_two_percent_of_exact(n, seed):
    cost, zero = _problem(n, jitter=30.0, seed=seed)
    exact = order_mod.path_cost(order_mod._held_karp(cost, zero, zero), cost, zero, zero)
    heur = order_mod.order(cost, zero, zero, exact_limit=0)
    assert sorted(k // 2 for k in heur) == list(range(n))
    assert order_mod.path_cost(heur, cost, zero, zero) <= 1.02 * exact


def test_large_field_order_is_mostly_u_turns():
    """75 lanes 20 m apart (R = 32 m): a good order jumps 3-5 lanes, never to the neighbour."""
    cost, zero = _problem(75)
    nodes = order_mod.order(cost, zero, zero)
    assert sorted(k // 2 for k in nodes) == list(range(75))
    jumps = np.abs(np.diff([k // 2 for k in nodes]))
    assert np.mean((jumps >= 3) & (jumps <= 5)) > 0.9
    mean_turn = order_mod.path_cost(nodes, cost, zero, zero) / 74
    assert mean_turn < 125.0  # racetrack: U-turns of 116.7 m (d = 80) and bulbs of 134.8 m (d = 60)


def test_heuristic_honours_a_forced_start():
    cost, zero = _problem(30)
    start = np.full(60, np.inf)
    start[2 * 17 + 1] = 0.0
    nodes = order_mod.order(cost, start, zero)
    assert nodes[0] == 2 * 17 + 1
    assert np.isfinite(order_mod.path_cost(nodes, cost, start, zero))
