"""Lane order and direction for a fixed-wing aircraft: an asymmetric travelling-salesman path.

Each lane piece i is flown in direction d (0 along the lane, 1 against it): node 2*i + d. ``cost[k, l]``
is the turn (m, Dubins) from the exit of node k to the entry of node l, ``start[l]`` the transit from
the aircraft's start state, ``end[k]`` the way home after the last lane. Small problems are solved
exactly (Held-Karp over pieces and directions); larger ones start from racetrack (skip-lane),
boustrophedon and greedy orders and improve them with flips, relocations, segment reversals and exact
re-solves of sliding windows of consecutive pieces.
"""

from __future__ import annotations

import functools
import math

import numpy as np

#: pieces up to this many are ordered exactly (2^n * (2n)^2 work)
EXACT_LIMIT = 10
#: larger problems: runs of this many consecutive pieces are re-solved exactly, up to MAX_SWEEPS times
WINDOW = 8
MAX_SWEEPS = 6


def path_cost(nodes: list[int], cost: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """Total length (m) of a node sequence: transit in, turns, way home."""
    idx = np.asarray(nodes)
    return float(start[idx[0]] + end[idx[-1]] + cost[idx[:-1], idx[1:]].sum())


def order(
    cost: np.ndarray,
    start: np.ndarray,
    end: np.ndarray,
    strips: list[int] | None = None,
    exact_limit: int = EXACT_LIMIT,
    improve: bool = True,
) -> list[int]:
    """Best node sequence visiting every piece once (see the module docstring).

    strips: the strip index of each piece (for the skip-lane seeds of the heuristic).
    Entries of ``start`` that are inf forbid starting there (an entry preference).
    improve: run the heuristic's local search (off for a quick estimate of one candidate angle).
    """
    pieces = cost.shape[0] // 2
    if pieces == 1:
        return [int(np.argmin(start + end))]
    if pieces <= exact_limit:
        return _held_karp(cost, start, end)
    return _heuristic(cost, start, end, strips if strips is not None else list(range(pieces)), improve)


def _held_karp(cost, start, end) -> list[int]:
    n_nodes = cost.shape[0]
    pieces = n_nodes // 2
    nodes = np.arange(n_nodes)
    bits = 1 << (nodes // 2)
    full = 1 << pieces
    dp = np.full((full, n_nodes), np.inf)
    parent = np.full((full, n_nodes), -1, dtype=np.int64)
    dp[bits, nodes] = start
    popcount = _popcount(pieces)
    for size in range(1, pieces):
        masks = np.flatnonzero(popcount == size)
        vals = dp[masks]
        total = vals[:, :, None] + cost[None, :, :]
        prev = np.argmin(total, axis=1)
        best = np.take_along_axis(total, prev[:, None, :], axis=1)[:, 0, :]
        new_masks = masks[:, None] | bits[None, :]
        free = (masks[:, None] & bits[None, :]) == 0
        rows, cols = np.nonzero(free & np.isfinite(best))
        dp[new_masks[rows, cols], cols] = best[rows, cols]
        parent[new_masks[rows, cols], cols] = prev[rows, cols]
    last = int(np.argmin(dp[full - 1] + end))
    seq, mask = [last], full - 1
    while parent[mask, seq[-1]] >= 0:
        node = seq[-1]
        seq.append(int(parent[mask, node]))
        mask &= ~int(bits[node])
    return seq[::-1]


@functools.lru_cache(maxsize=16)
def _popcount(bits: int) -> np.ndarray:
    """Number of set bits of every mask below 2**bits."""
    counts = np.zeros(1 << bits, dtype=np.int64)
    for b in range(bits):
        counts[1 << b : 2 << b] = counts[: 1 << b] + 1
    return counts


def _directions(pieces: list[int], cost, start, end) -> list[int]:
    """Best direction for each piece of a fixed piece order (Viterbi over two states per piece)."""
    acc = [start[2 * pieces[0]], start[2 * pieces[0] + 1]]
    back = []
    for prev_p, p in zip(pieces[:-1], pieces[1:], strict=True):
        step, choice = [], []
        for d in (0, 1):
            opts = [acc[e] + cost[2 * prev_p + e][2 * p + d] for e in (0, 1)]
            e = 0 if opts[0] <= opts[1] else 1
            step.append(opts[e])
            choice.append(e)
        acc, back = step, back + [choice]
    d = 0 if acc[0] + end[2 * pieces[-1]] <= acc[1] + end[2 * pieces[-1] + 1] else 1
    dirs = [d]
    for choice in reversed(back):
        d = choice[d]
        dirs.append(d)
    dirs.reverse()
    return [2 * p + d for p, d in zip(pieces, dirs, strict=True)]


def _seeds(strips: list[int], cost, start) -> list[list[int]]:
    """Piece orders to start from: boustrophedon, skip-lane racetracks, greedy nearest turn."""
    by_strip = sorted(range(len(strips)), key=lambda i: (strips[i], i))
    n = len(by_strip)
    seeds = [by_strip, by_strip[::-1]]
    # skip-lane seeds around the cheapest jump from the first strip (about 2R / spacing lanes)
    first_turns = [
        min(cost[2 * by_strip[0] + d, 2 * by_strip[j] + e] for d in (0, 1) for e in (0, 1))
        for j in range(1, n)
    ]
    best_jump = 1 + int(np.argmin(first_turns))
    for k in range(max(2, best_jump - 1), min(n // 2, best_jump + 2) + 1):
        seq = []
        for base in range(0, n, 2 * k):
            block = by_strip[base : base + 2 * k]
            half = math.ceil(len(block) / 2)
            for j in range(half):
                seq.append(block[j])
                if j + half < len(block):
                    seq.append(block[j + half])
        seeds += [seq, seq[::-1]]
    first = int(np.argmin(start))
    seq_nodes, seen = [first], {first // 2}
    while len(seq_nodes) < n:
        row = cost[seq_nodes[-1]]
        cand = [(row[k], k) for k in range(2 * n) if k // 2 not in seen]
        nxt = min(cand)[1]
        seq_nodes.append(nxt)
        seen.add(nxt // 2)
    seeds.append([k // 2 for k in seq_nodes])
    return seeds


def _heuristic(cost, start, end, strips, improve: bool) -> list[int]:
    c = cost.tolist()
    s = list(map(float, start))
    e = list(map(float, end))
    best, best_len = None, math.inf
    for seed in _seeds(strips, cost, start):
        nodes = _directions(seed, c, s, e)
        length = path_cost(nodes, cost, start, end)
        if best is None or length < best_len:
            best, best_len = nodes, length
    if not improve:
        return best
    nodes = _improve(best, c, s, e)
    for _ in range(MAX_SWEEPS):
        polished = _window_polish(nodes, cost, start, end)
        if polished is None:
            break
        nodes = _improve(polished, c, s, e)
    return nodes


def _window_polish(nodes: list[int], cost, start, end) -> list[int] | None:
    """Re-solve every run of WINDOW consecutive pieces exactly, its neighbours fixed; None if no gain."""
    n = len(nodes)
    gained = False
    nodes = list(nodes)
    for i in range(0, max(1, n - WINDOW + 1)):
        sub = nodes[i : i + WINDOW]
        ids = np.array([2 * (k // 2) + d for k in sub for d in (0, 1)])
        sub_start = cost[nodes[i - 1], ids] if i > 0 else start[ids]
        sub_end = cost[ids, nodes[i + len(sub)]] if i + len(sub) < n else end[ids]
        sub_cost = cost[np.ix_(ids, ids)]
        local = [int(np.flatnonzero(ids == k)[0]) for k in sub]
        before = path_cost(local, sub_cost, sub_start, sub_end)
        best = _held_karp(sub_cost, sub_start, sub_end)
        if path_cost(best, sub_cost, sub_start, sub_end) < before - 1e-6:
            nodes[i : i + len(sub)] = [int(ids[k]) for k in best]
            gained = True
    return nodes if gained else None


def _improve(nodes: list[int], c, s, e, max_passes: int = 50) -> list[int]:
    """Local search: flip a piece's direction, move a piece, or reverse a run of pieces."""
    n = len(nodes)

    def link(a, b):
        # a, b may be None for the virtual start/end of the path
        if a is None:
            return s[b]
        if b is None:
            return e[a]
        return c[a][b]

    for _ in range(max_passes):
        improved = False
        # segment reversal with every direction flipped (2-opt for direction-dependent costs)
        fwd = [c[nodes[t]][nodes[t + 1]] for t in range(n - 1)]
        rev = [c[nodes[t + 1] ^ 1][nodes[t] ^ 1] for t in range(n - 1)]
        pf = [0.0]
        pr = [0.0]
        for t in range(n - 1):
            pf.append(pf[-1] + fwd[t])
            pr.append(pr[-1] + rev[t])
        for i in range(n):
            before = nodes[i - 1] if i > 0 else None
            for j in range(i, n):
                after = nodes[j + 1] if j + 1 < n else None
                old = link(before, nodes[i]) + link(nodes[j], after) + pf[j] - pf[i]
                new = link(before, nodes[j] ^ 1) + link(nodes[i] ^ 1, after) + pr[j] - pr[i]
                if new < old - 1e-6:
                    nodes[i : j + 1] = [k ^ 1 for k in reversed(nodes[i : j + 1])]
                    improved = True
                    break
            if improved:
                break
        if improved:
            continue
        # relocation of one piece (either direction) to another place
        for i in range(n):
            node = nodes[i]
            before = nodes[i - 1] if i > 0 else None
            after = nodes[i + 1] if i + 1 < n else None
            removed = link(before, node) + link(node, after) - link(before, after) if n > 1 else 0.0
            rest = nodes[:i] + nodes[i + 1 :]
            best_gain, best_at = 1e-6, None
            for j in range(len(rest) + 1):
                a = rest[j - 1] if j > 0 else None
                b = rest[j] if j < len(rest) else None
                base = link(a, b) if (a is not None or b is not None) else 0.0
                for cand in (node, node ^ 1):
                    gain = removed - (link(a, cand) + link(cand, b) - base)
                    if gain > best_gain:
                        best_gain, best_at = gain, (j, cand)
            if best_at is not None:
                j, cand = best_at
                nodes = rest[:j] + [cand] + rest[j:]
                improved = True
                break
        if not improved:
            break
    return nodes
