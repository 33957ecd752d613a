"""Travelling-salesman routes over a layout's distance matrix (2-40 stops).

Every variant is reduced to one problem: a *path with fixed end points* over an
augmented matrix.

* open path from ``start``, free end: a dummy end node at distance 0 from all;
* open path from ``start`` to ``end``;
* closed tour from ``start`` back to it: the end node is a copy of ``start``.

Small instances (``len(stops) <= exact_max``, 8 by default) are solved exactly
with a layer-vectorised Held-Karp DP; larger ones by nearest neighbour and by
cheapest insertion, each then improved by best-improvement 2-opt and Or-opt
(segments of 1-3 stops, both orientations) until neither improves, the better
of the two kept, all in numpy.

2-opt and reversed-segment Or-opt moves are exact only on a symmetric matrix (a
reversed segment costs the same); on an asymmetric one (one-way aisles) the
heuristic keeps to forward Or-opt moves.

Warehouse-style alternatives (S-shape, largest gap) live in ``aisle_routing``.
"""

from __future__ import annotations

import functools

import numpy as np

EXACT_MAX = 8  # Held-Karp up to this many stops (well under 1 ms in numpy)


def route_length(dist: np.ndarray, order: np.ndarray, start: int | None = None,
                 end: int | None = None, closed: bool = False) -> float:
    """Length of visiting ``order`` (indices into ``dist``) from ``start`` to ``end``."""
    seq = list(order)
    if start is not None:
        seq = [start] + seq
    if closed:
        seq = seq + [seq[0]]
    elif end is not None:
        seq = seq + [end]
    if len(seq) < 2:
        return 0.0
    s = np.asarray(seq, dtype=np.int64)
    return float(dist[s[:-1], s[1:]].sum())


def solve(dist: np.ndarray, stops, start: int | None = None, end: int | None = None,
          closed: bool = False, exact_max: int = EXACT_MAX) -> np.ndarray:
    """Order in which to visit ``stops`` (node ids into the square matrix ``dist``).

    ``start``/``end`` are node ids not counted among the stops (``end`` is
    ignored when ``closed``). Without ``start`` a closed tour starts at the
    first stop and an open path may start anywhere (a free start is a dummy
    node too). Returns the stops (deduplicated, start/end excluded) in visiting
    order as an int64 array.
    """
    dist = np.asarray(dist)
    if dist.ndim != 2 or dist.shape[0] != dist.shape[1]:
        raise ValueError(f"dist must be a square matrix, got shape {dist.shape}")
    stops = np.unique(np.asarray(stops, dtype=np.int64).ravel()) if len(stops) else np.zeros(0, np.int64)
    n_nodes = dist.shape[0]
    for name, v in (("start", start), ("end", end)):
        if v is not None and not 0 <= v < n_nodes:
            raise ValueError(f"{name}={v} out of range for a {n_nodes}-node matrix")
    if stops.size and (stops.min() < 0 or stops.max() >= n_nodes):
        raise ValueError(f"stop ids must lie in [0, {n_nodes}), got {stops.min()}..{stops.max()}")
    if start is not None:
        stops = stops[stops != start]
    if closed and start is None:
        if stops.size <= 1:
            return stops
        first = int(stops[0])
        return np.concatenate(([first], solve(dist, stops[1:], first, None, True, exact_max)))
    if end is not None and not closed:
        stops = stops[stops != end]
    n = stops.size
    if n <= 1:
        return stops
    # Augmented matrix: rows/cols 0..n-1 = stops, n = start, n+1 = end.
    idx = np.empty(n + 2, dtype=np.int64)
    idx[:n] = stops
    sub = np.zeros((n + 2, n + 2), dtype=np.float64)
    core = dist[np.ix_(stops, stops)].astype(np.float64)
    sub[:n, :n] = core
    if start is not None:
        sub[n, :n] = dist[start, stops]
    if closed:
        sub[:n, n + 1] = dist[stops, start]
    elif end is not None:
        sub[:n, n + 1] = dist[stops, end]
    # else: free end (zeros); free start likewise when start is None.
    if not np.all(np.isfinite(sub[: n + 1, : n + 2][:, np.r_[0:n, n + 1]])):
        raise ValueError("some stops are unreachable from each other (infinite distance)")
    if n <= exact_max:
        order = _held_karp(sub, n)
    else:
        order = _heuristic(sub, n)
    return stops[order]


@functools.lru_cache(maxsize=64)
def _hk_tables(n: int):
    """Per-size index tables of the Held-Karp layers (cached)."""
    bits = 1 << np.arange(n)
    masks = np.arange(1 << n)
    pop = ((masks[:, None] & bits[None, :]) != 0).sum(axis=1)
    layers = []
    for k in range(2, n + 1):
        layer = masks[pop == k]
        has = (layer[:, None] & bits[None, :]) != 0
        prev = layer[:, None] ^ bits[None, :]
        pen = np.where(has, 0.0, np.inf)
        layers.append((layer, prev, pen))
    return bits, layers


def _held_karp(sub: np.ndarray, n: int) -> np.ndarray:
    """Exact shortest path start(n) -> all of 0..n-1 -> end(n+1); returns the stop order."""
    bits, layers = _hk_tables(n)
    full = (1 << n) - 1
    dp = np.full((1 << n, n), np.inf)
    dp[bits, np.arange(n)] = sub[n, :n]
    dT = sub[:n, :n].T[None, :, :]  # dT[0, j, i] = d(i -> j)
    for layer, prev, pen in layers:
        dp[layer] = (dp[prev] + dT).min(axis=2) + pen
    # Backtrack by recomputing the argmin (cheaper than storing parents).
    d = sub[:n, :n]
    j = int(np.argmin(dp[full] + sub[:n, n + 1]))
    order = [j]
    mask = full
    while mask != (1 << j):
        mask ^= 1 << j
        row = dp[mask] + d[:, j]
        j = int(np.argmin(row))
        order.append(j)
    return np.asarray(order[::-1], dtype=np.int64)


@functools.lru_cache(maxsize=64)
def _move_tables(n_nodes: int):
    """Index tables of all 2-opt and Or-opt moves on a path of ``n_nodes`` nodes (end points fixed)."""
    m = n_nodes - 1                              # edges k = (path[k], path[k+1])
    ti, tj = np.triu_indices(m, k=2)             # 2-opt: reverse path[i+1 .. j]
    n_int = n_nodes - 2
    S, L, K = [], [], []
    for seg in (1, 2, 3):
        if seg >= n_int:
            break
        for s in range(1, n_int - seg + 2):
            for k in range(m):
                if s - 1 <= k <= s + seg - 1:
                    continue
                S.append(s); L.append(seg); K.append(k)
    S = np.asarray(S, dtype=np.int64)
    L = np.asarray(L, dtype=np.int64)
    K = np.asarray(K, dtype=np.int64)
    return ti, tj, S, L, K


def _improve(sub: np.ndarray, path: np.ndarray, max_iter: int = 1000, symmetric: bool = True) -> np.ndarray:
    """Best-improvement 2-opt + Or-opt until a local optimum; returns the path.

    On an asymmetric matrix only forward segment moves are exact, so 2-opt and
    reversed Or-opt moves are left out there.
    """
    ti, tj, S, L, K = _move_tables(path.size)
    if not symmetric:
        ti = ti[:0]
    for _ in range(max_iter):
        a = path[:-1]
        b = path[1:]
        ab = sub[a, b]
        best_g, best_mv = -1e-9, None
        if ti.size:
            ai, aj, bi, bj = a[ti], a[tj], b[ti], b[tj]
            g2 = sub[ai, aj] + sub[bi, bj] - ab[ti] - ab[tj]
            k2 = int(g2.argmin())
            if g2[k2] < best_g:
                best_g, best_mv = g2[k2], ("2", k2)
        if S.size:
            first = path[S]
            last = path[S + L - 1]
            prv = path[S - 1]
            nxt = path[S + L]
            ka, kb = a[K], b[K]
            base = sub[prv, nxt] - sub[prv, first] - sub[last, nxt] - ab[K]
            gf = base + sub[ka, first] + sub[last, kb]
            gr = base + sub[ka, last] + sub[first, kb]
            kf = int(gf.argmin())
            kr = int(gr.argmin())
            if gf[kf] < best_g:
                best_g, best_mv = gf[kf], ("of", kf)
            if symmetric and gr[kr] < best_g:
                best_g, best_mv = gr[kr], ("or", kr)
        if best_mv is None:
            return path
        kind, idx = best_mv
        if kind == "2":
            i, j = ti[idx], tj[idx]
            path[i + 1 : j + 1] = path[i + 1 : j + 1][::-1].copy()
        else:
            s0, seg, k = int(S[idx]), int(L[idx]), int(K[idx])
            piece = path[s0 : s0 + seg].copy()
            if kind == "or":
                piece = piece[::-1]
            rest = np.concatenate((path[:s0], path[s0 + seg :]))
            pos = k + 1 if k < s0 else k + 1 - seg
            path = np.concatenate((rest[:pos], piece, rest[pos:]))
    return path


def _nearest_neighbour(sub: np.ndarray, n: int) -> np.ndarray:
    rows = sub[:, :n].tolist()
    left = set(range(n))
    order = []
    cur = n
    while left:
        r = rows[cur]
        cur = min(left, key=r.__getitem__)
        left.discard(cur)
        order.append(cur)
    return np.asarray(order, dtype=np.int64)


def _cheapest_insertion(sub: np.ndarray, n: int) -> np.ndarray:
    """Grow the path start -> end by inserting, each time, the stop that adds least."""
    rows = sub.tolist()
    path = [n, n + 1]
    left = list(range(n))
    while left:
        best, bc, bk = np.inf, 0, 0
        for ci, c in enumerate(left):
            rc = rows[c]
            for k in range(len(path) - 1):
                a, b = path[k], path[k + 1]
                v = rows[a][c] + rc[b] - rows[a][b]
                if v < best:
                    best, bc, bk = v, ci, k
        path.insert(bk + 1, left.pop(bc))
    return np.asarray(path[1:-1], dtype=np.int64)


def _path_cost(sub: np.ndarray, path: np.ndarray) -> float:
    return float(sub[path[:-1], path[1:]].sum())


def _heuristic(sub: np.ndarray, n: int) -> np.ndarray:
    """Nearest neighbour and cheapest insertion, each improved by 2-opt + Or-opt; the better wins."""
    best, best_c = None, np.inf
    core = sub[:n, :n]
    symmetric = bool(np.allclose(core, core.T))
    for build in (_nearest_neighbour, _cheapest_insertion):
        path = np.concatenate(([n], build(sub, n), [n + 1]))
        path = _improve(sub, path, symmetric=symmetric)
        c = _path_cost(sub, path)
        if c < best_c - 1e-12:
            best, best_c = path, c
    return best[1:-1].copy()
