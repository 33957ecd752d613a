"""Does one learner reach a pick-rate level in fewer episodes than another, seed by seed?

A mean curve can reach a level sooner because one lucky seed pulls it up; the
seed-by-seed reading asks whether a run of the fast learner tends to get there
before a run of the slow one. Each run's per-episode pick rates are smoothed by a
trailing mean, its first episode at the level is read off, and the two sets of
first episodes are compared by a one-sided Mann-Whitney U test. The p-value is
exact: every split of the pooled runs into the two groups is counted (runs that
never reach the level tie at one past the longest run, and the permutation
distribution handles those ties exactly, which the normal approximation does not).
Past a million splits (from 11 + 12 runs; 11 + 11 is the largest exact case) the splits
are sampled instead, 200,000 of them from a fixed seed, so the p-value is still
reproducible; the result says which. Runs should be of equal length: a shorter run that
has not reached the level by its end counts as never reaching it, which may wrong it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import comb

import numpy as np

from warehouse.experiments.curves import smooth

# Counting every split is quick up to this many (9 + 9 runs: 48,620 splits); past it the splits are sampled.
MAX_EXACT_SPLITS = 1_000_000
SAMPLED_SPLITS = 200_000


@dataclass(frozen=True)
class SoonerTest:
    level: float
    never: int                  # the episode number given to a run that never reaches the level
    fast: tuple[int, ...]       # first episode at the level, per run of the learner expected to be faster
    slow: tuple[int, ...]
    fast_first: float           # pairs (fast run, slow run) where the fast run gets there first; ties count 1/2
    pairs: int
    p_value: float              # one-sided: P(U <= observed) when both groups come from one distribution
    exact: bool = True          # every split counted; False: SAMPLED_SPLITS sampled splits (more runs)

    @property
    def fast_median(self) -> float:
        return float(np.median(self.fast))

    @property
    def slow_median(self) -> float:
        return float(np.median(self.slow))


def first_episode_at(pick_rates: Sequence[float], level: float, window: int) -> int | None:
    """The first episode (1-based) whose trailing mean over ``window`` episodes is at least ``level``, from the
    first full window on: before it the mean is over fewer episodes, and one lucky first episode "reached" a level
    at episode 1. (A run shorter than the window is read on its partial means.)"""
    curve = smooth(np.asarray(pick_rates, dtype=np.float64), window)
    if curve.size >= window:
        curve[:window - 1] = -np.inf
    return first_crossing(curve, level)


def first_crossing(curve: Sequence[float], level: float) -> int | None:
    """The first episode (1-based) at which an already smoothed curve is at least ``level``; None if never."""
    hits = np.flatnonzero(np.asarray(curve) >= level)
    return int(hits[0]) + 1 if hits.size else None


def sooner_test(fast_runs: Sequence[Sequence[float]], slow_runs: Sequence[Sequence[float]], level: float, *,
                window: int = 100) -> SoonerTest:
    """Compare the first episodes at ``level`` of two learners' runs (each a list of per-episode pick rates)."""
    if len(fast_runs) < 2 or len(slow_runs) < 2:
        raise ValueError(f"a seed-by-seed test needs at least 2 runs of each learner, got "
                         f"{len(fast_runs)} and {len(slow_runs)}")
    never = max(len(r) for r in (*fast_runs, *slow_runs)) + 1
    fast = tuple(first_episode_at(r, level, window) or never for r in fast_runs)
    slow = tuple(first_episode_at(r, level, window) or never for r in slow_runs)
    u_fast_later, p_value, exact = _mann_whitney_less(fast, slow)
    pairs = len(fast) * len(slow)
    return SoonerTest(level=level, never=never, fast=fast, slow=slow, fast_first=pairs - u_fast_later,
                      pairs=pairs, p_value=p_value, exact=exact)


def _mann_whitney_less(x: Sequence[float], y: Sequence[float]) -> tuple[float, float, bool]:
    """(U of x: pairs where x's value is larger, ties counting 1/2; P(U_x <= observed) over the splits of the
    pooled values into groups of len(x) and len(y); whether every split was counted)."""
    exact = comb(len(x) + len(y), len(x)) <= MAX_EXACT_SPLITS
    try:
        from scipy.stats import PermutationMethod, mannwhitneyu
    except ImportError as exc:  # scipy is in the test extra
        raise RuntimeError("the seed-by-seed test needs scipy: pip install scipy") from exc
    # n_resamples=inf: scipy counts every split (exact, ties included) instead of sampling them.
    method = (PermutationMethod(n_resamples=np.inf) if exact
              else PermutationMethod(n_resamples=SAMPLED_SPLITS, random_state=0))
    result = mannwhitneyu(x, y, alternative="less", method=method)
    return float(result.statistic), float(result.pvalue), exact
