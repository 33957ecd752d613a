"""Order locations drawn in C++ with numpy's own bit generator (``warehouse._core.draw_order_locations``).

``OrderSampler.sample_given`` takes each order's distinct items with ``Generator.choice(replace=False)``,
one numpy call per order. The rollout planner redraws every future order at every decision, and
those calls were a third of its time. The C++ draws make the same calls on the generator's
``bitgen_t`` (``BitGenerator.capsule``), so they give numpy's numbers and leave the generator where
numpy would: an episode or a planner is the same with them as without.

numpy may change ``choice``'s algorithm in a release, so before the first use in a process
``native_draws_agree`` compares the two on a set of draws. If they differ, it warns once and the
sampler keeps numpy's own calls.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

try:
    from warehouse._core import choose_without_replacement, draw_order_locations  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - an install without the extension draws with numpy alone
    choose_without_replacement = draw_order_locations = None

# (seed, population, size, weighted): small and large orders, collisions in Floyd's set, skewed weights
# that need several rounds, and numpy's other branch (a partial shuffle of a population over 10,000).
_AGREEMENT_CASES = [(seed, population, size, weighted)
                    for seed in range(3)
                    for population, size in ((7, 7), (60, 5), (60, 40), (1_000, 12), (20_001, 450))
                    for weighted in (False, True)]


def _agreement_failure() -> str | None:
    """None when the C++ draws equal numpy's on every case, else what differed."""
    for seed, population, size, weighted in _AGREEMENT_CASES:
        ours, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        p = None
        if weighted:
            p = ours.random(population) ** 4
            p /= p.sum()
            theirs.random(population)
        got = choose_without_replacement(ours.bit_generator, population, size, p)
        want = theirs.choice(population, size=size, replace=False, p=p)
        if not np.array_equal(got, want) or ours.bit_generator.state != theirs.bit_generator.state:
            kind = "weighted" if weighted else "uniform"
            return f"{kind} choice of {size} from {population} (seed {seed})"
    return None


@functools.cache
def native_draws_agree() -> bool:
    """Can ``draw_locations`` be used: is the extension built and does it draw as this numpy does?"""
    if draw_order_locations is None:
        return False
    failure = _agreement_failure()
    if failure is not None:
        warnings.warn(f"the C++ order draws differ from numpy {np.__version__}'s Generator.choice on a {failure}; "
                      "orders are drawn with numpy (slower, same episodes)", RuntimeWarning, stacklevel=2)
        return False
    return True


def draw_locations(rng: np.random.Generator, counts: np.ndarray, weights: np.ndarray | None,
                   n_items: int, offset: int) -> tuple[np.ndarray, np.ndarray]:
    """(offsets, locations): for each order in turn ``counts[i]`` distinct item indices drawn from ``rng``
    as ``rng.choice(n_items, counts[i], replace=False, p=weights)`` draws them, sorted, plus ``offset``
    (int32). Call only when ``native_draws_agree()``."""
    # counts as given: the binding refuses what is not whole numbers (a cast here truncated 1.7 lines to 1)
    return draw_order_locations(rng.bit_generator, np.asarray(counts), weights, int(n_items), int(offset))
