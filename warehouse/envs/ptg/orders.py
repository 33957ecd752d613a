"""Order sampling from an order profile (schemas/orders.schema.json).

An order is a set of distinct item locations (its order-lines) with a unit count
each. What the episode generator draws, in this order (the seed contract):

1. the storage assignment (which item location gets which popularity rank): one
   permutation per episode when ``popularity.assignment == "random"``; none for
   ``nearest_depot`` (ranks follow the distance to the nearest delivery location)
   or ``uniform`` popularity;
2. the line counts of all orders at once, then for each order in turn its
   locations (without replacement, weighted by popularity) and its units per line;
3. for Poisson release, the gaps between order arrivals (``release_times``).

Release ``static``: every order exists at t = 0 and AGVs take them in index order
(``queue`` behaves the same, since an AGV holds one order at a time); ``poisson``: the
first ``initial`` orders at t = 0, the others arrive at ``rate_per_hour``.

Counts are clipped to ``[1, max_lines]``; ``max_lines`` is the profile's ``max``
when given, otherwise a cap that real draws practically never reach
(mean + 4 standard deviations, at least 2) and never above the item count.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from warehouse.compile.compiled import CompiledLayout
from warehouse.envs.ptg.order_draws import draw_locations, native_draws_agree

DEFAULT_LINES = {"distribution": "shifted_poisson", "mean": 5.0, "shift": 1}
DEFAULT_UNITS = {"distribution": "fixed", "value": 1}


def _mean_sd(dist: dict[str, Any]) -> tuple[float, float]:
    kind = dist["distribution"]
    shift = int(dist.get("shift", 1))
    if kind == "fixed":
        return float(dist["value"]), 0.0
    if kind == "empirical":
        v = np.asarray(dist["values"], float)
        w = np.asarray(dist["weights"], float)
        w = w / w.sum()
        m = float((v * w).sum())
        return m, float(math.sqrt(max(((v - m) ** 2 * w).sum(), 0.0)))
    m = float(dist["mean"]) - shift
    if kind == "shifted_poisson":
        var = m
    elif kind == "negative_binomial":
        var = m + m * m / float(dist["dispersion"])
    elif kind == "geometric":
        p = 1.0 / (m + 1.0)
        var = (1 - p) / (p * p)
    else:
        raise ValueError(f"unknown count distribution {kind!r}")
    return m + shift, math.sqrt(max(var, 0.0))


def count_cap(dist: dict[str, Any], limit: int | None = None) -> int:
    """Largest count this distribution yields after clipping."""
    kind = dist["distribution"]
    if "max" in dist:
        cap = int(dist["max"])
    elif kind == "fixed":
        cap = int(dist["value"])
    elif kind == "empirical":
        cap = int(max(dist["values"]))
    else:
        m, sd = _mean_sd(dist)
        cap = max(2, math.ceil(m + 4 * sd))
    if limit is not None:
        cap = min(cap, int(limit))
    return max(cap, 1)


def draw_counts(dist: dict[str, Any], size: int, rng: np.random.Generator, cap: int) -> np.ndarray:
    """``size`` counts from ``dist``, clipped to [1, cap]."""
    kind = dist["distribution"]
    shift = int(dist.get("shift", 1))
    if kind == "fixed":   # no draw; clipped here, as np.clip costs more than the rest (the planner draws 100k's)
        return np.full(size, min(max(int(dist["value"]), 1), cap), dtype=np.int64)
    if kind == "shifted_poisson":
        out = shift + rng.poisson(max(float(dist["mean"]) - shift, 0.0), size)
    elif kind == "negative_binomial":
        m = max(float(dist["mean"]) - shift, 1e-12)
        r = float(dist["dispersion"])
        out = shift + rng.negative_binomial(r, r / (r + m), size)
    elif kind == "geometric":
        m = max(float(dist["mean"]) - shift, 0.0)
        out = shift - 1 + rng.geometric(1.0 / (m + 1.0), size)
    elif kind == "empirical":
        v = np.asarray(dist["values"], dtype=np.int64)
        w = np.asarray(dist["weights"], dtype=float)
        out = v[rng.choice(v.size, size=size, p=w / w.sum())]
    else:
        raise ValueError(f"unknown count distribution {kind!r}")
    return np.clip(out, 1, cap).astype(np.int64)


def popularity_weights(layout: CompiledLayout, popularity: dict[str, Any],
                       rng: np.random.Generator) -> np.ndarray | None:
    """Probability of each item location (index over items, not all locations); None = uniform."""
    model = popularity.get("model", "uniform")
    n = layout.n_items
    if model == "uniform":
        return None
    if model == "zipf":
        by_rank = np.arange(1, n + 1, dtype=float) ** -float(popularity["alpha"])
    elif model == "abc":
        by_rank = np.zeros(n)
        start = 0
        classes = popularity["classes"]
        for k, c in enumerate(classes):
            size = n - start if k == len(classes) - 1 else round(c["share_of_items"] * n)
            size = max(0, min(size, n - start))
            if size:
                by_rank[start:start + size] = float(c["share_of_picks"]) / size
            start += size
    else:
        raise ValueError(f"unknown popularity model {model!r}")
    assignment = popularity.get("assignment", "random")
    if assignment == "random":
        rank_of_item = rng.permutation(n)
    elif assignment == "nearest_depot":
        items = np.arange(layout.n_delivery, layout.n_locations)
        d = layout.location_distance(items[:, None], np.arange(layout.n_delivery)[None, :]).min(axis=1)
        rank_of_item = np.empty(n, dtype=np.int64)
        rank_of_item[np.argsort(d, kind="stable")] = np.arange(n)
    else:
        raise ValueError(f"unknown storage assignment {assignment!r}")
    w = by_rank[rank_of_item]
    total = w.sum()
    if not total > 0:
        raise ValueError("popularity weights sum to zero")
    return w / total


def flatten_orders(locs: list, units: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orders as lists (``OrderSampler.sample_given``'s, or an episode's) as flat arrays: (offsets int64,
    locations int32, units int32), order i holding ``locations[offsets[i]:offsets[i + 1]]``."""
    offsets = np.zeros(len(locs) + 1, np.int64)
    np.cumsum([len(o) for o in locs], out=offsets[1:])
    def flat(parts: list) -> np.ndarray:
        return np.concatenate(parts).astype(np.int32) if len(parts) else np.zeros(0, np.int32)
    return offsets, flat(locs), flat(units)


def _clean(block: dict[str, Any]) -> dict[str, Any]:
    """Drop unset (None) fields: the compiled profile spells every optional field out."""
    return {k: v for k, v in dict(block).items() if v is not None}


class OrderSampler:
    """Draws the orders of one episode from a layout's order profile."""

    def __init__(self, layout: CompiledLayout, profile: dict[str, Any] | None = None):
        profile = dict(profile if profile is not None else (layout.orders or {}))
        self.layout = layout
        self.lines = _clean(profile.get("lines_per_order") or DEFAULT_LINES)
        self.units = _clean(profile.get("units_per_line") or DEFAULT_UNITS)
        self.popularity = _clean(profile.get("popularity") or {"model": "uniform"})
        self.release = _clean(profile.get("release") or {"mode": "static"})
        mode = self.release.get("mode", "static")
        if mode not in ("static", "queue", "poisson"):
            raise ValueError(f"unknown release mode {mode!r}")
        # An AGV holds one order at a time, so a request queue of any size releases the
        # next order the moment an AGV is free: the same as static release.
        self.release_mode = "static" if mode == "queue" else mode
        repl = _clean(profile.get("replenishment") or {})
        self.replenish_p = float(repl.get("probability_per_pick", 0.0))
        self.replenish_s = float(repl.get("duration_s", 0.0))
        self.max_lines = count_cap(self.lines, layout.n_items)
        self.max_units = count_cap(self.units)

    def sample(self, n_orders: int, rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """(locations, units) per order; locations are global location ids, sorted. Draws the episode's
        storage assignment first (``item_weights``), then the orders (``sample_given``)."""
        return self.sample_given(self.item_weights(rng), n_orders, rng)

    def item_weights(self, rng: np.random.Generator) -> np.ndarray | None:
        """One episode's pick probability per item location (None = uniform): with ranked popularity
        and ``assignment: random``, a fresh storage assignment of the ranks."""
        return popularity_weights(self.layout, self.popularity, rng)

    def sample_given(self, weights: np.ndarray | None, n_orders: int,
                     rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """``n_orders`` orders drawn with the item probabilities ``weights`` (from ``item_weights``).
        A planner that redraws an episode's future orders keeps the episode's own weights: where the
        popular items are stored is a fact of the warehouse, not of the future."""
        if self._drawn_in_cpp():
            offsets, locs, units = self.sample_given_flat(weights, n_orders, rng)
            cut = offsets[1:-1]
            return np.split(locs, cut), np.split(units, cut)
        return self._draw_orders(draw_counts(self.lines, n_orders, rng, self.max_lines), weights, rng)

    def sample_given_flat(self, weights: np.ndarray | None, n_orders: int,
                          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``sample_given``'s draw, the same numbers, as flat arrays (offsets, locations, units): order i
        holds ``locations[offsets[i]:offsets[i + 1]]``. The rollout planner's C++ tries take this form."""
        counts = draw_counts(self.lines, n_orders, rng, self.max_lines)
        if self._drawn_in_cpp():
            offsets, locs = draw_locations(rng, counts, weights, self.layout.n_items, self.layout.n_delivery)
            return offsets, locs, draw_counts(self.units, locs.size, None, self.max_units).astype(np.int32)
        return flatten_orders(*self._draw_orders(counts, weights, rng))

    def _drawn_in_cpp(self) -> bool:
        """Are the orders' locations drawn in C++? When units per line need no draw (an order's draws are then its
        locations alone) and the C++ draws agree with this numpy's."""
        return self.units["distribution"] == "fixed" and native_draws_agree()

    def _draw_orders(self, counts: np.ndarray, weights: np.ndarray | None,
                     rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Each order's locations (numpy's choice, one call per order), then its units, in turn."""
        n = self.layout.n_items
        off = self.layout.n_delivery
        locs, units = [], []
        for k in counts:
            if weights is None:
                pick = rng.choice(n, size=int(k), replace=False)
            else:
                pick = rng.choice(n, size=int(k), replace=False, p=weights)
            locs.append(np.sort(pick).astype(np.int32) + off)
            units.append(draw_counts(self.units, int(k), rng, self.max_units).astype(np.int32))
        return locs, units

    def release_times(self, n_orders: int, rng: np.random.Generator) -> np.ndarray:
        """Seconds at which each order becomes available (sorted; all 0 for static release).

        Poisson: the first ``initial`` orders at 0, then exponential gaps of mean
        ``3600 / rate_per_hour`` (drawn after the orders themselves)."""
        out = np.zeros(n_orders)
        if self.release_mode != "poisson":
            return out
        initial = min(int(self.release.get("initial", 0)), n_orders)
        gaps = rng.exponential(3600.0 / float(self.release["rate_per_hour"]), n_orders - initial)
        out[initial:] = np.cumsum(gaps)
        return out
