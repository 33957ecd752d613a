"""Order draws in C++ (warehouse.envs.ptg.order_draws): numpy's numbers and generator state, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import warehouse._core as core   # built with the package: a missing extension fails here, not skips
import warehouse.envs.ptg.order_draws as order_draws
import warehouse.envs.ptg.orders as orders
from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.orders import OrderSampler, draw_counts
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii

LAY = ptg_from_ascii(aisle_ascii(4, 10), n_agvs=2, n_pickers=1, levels=2)

# (population, size): Floyd's set with and without collisions, a whole population, numpy's other branch
# (a partial shuffle of a population over 10,000 when the sample is over a 50th of it) and its edge.
SIZES = [(1, 1), (2, 1), (7, 7), (60, 5), (60, 40), (300, 150), (1_000, 12), (10_000, 400),
         (10_001, 201), (10_001, 200), (30_000, 2_000)]


def skewed(rng: np.random.Generator, n: int, zeros: int = 0) -> np.ndarray:
    """Weights far from uniform (several rounds of draws are needed), some of them 0."""
    p = rng.random(n) ** 6
    p[rng.permutation(n)[:zeros]] = 0.0
    return p / p.sum()


@pytest.mark.parametrize("population,size", SIZES)
@pytest.mark.parametrize("weighted", [False, True])
def test_cpp_choice_is_numpys_choice(population, size, weighted):
    for seed in range(6):
        ours, theirs = np.random.default_rng([seed, population]), np.random.default_rng([seed, population])
        for rng in (ours, theirs):   # 5 32-bit draws: one half of a 64-bit draw is left buffered in the state
            rng.choice(10, 3, replace=False)
        p = skewed(np.random.default_rng(seed), population, zeros=min(3, population - size)) if weighted else None
        got = core.choose_without_replacement(ours.bit_generator, population, size, p)
        want = theirs.choice(population, size=size, replace=False, p=p)
        assert got.dtype == np.int64 and np.array_equal(got, want)
        assert ours.bit_generator.state == theirs.bit_generator.state
        assert ours.random() == theirs.random()


def test_cpp_choice_refuses_what_numpy_refuses():
    bits = np.random.default_rng(0).bit_generator
    with pytest.raises(ValueError, match="cannot take 6 distinct items from 5"):
        core.choose_without_replacement(bits, 5, 6)
    with pytest.raises(ValueError, match="fewer items with probability > 0"):
        core.choose_without_replacement(bits, 4, 3, np.array([0.5, 0.5, 0.0, 0.0]))
    with pytest.raises(ValueError, match="one probability per item: 4 of them, got 3"):
        core.choose_without_replacement(bits, 4, 2, np.full(3, 1 / 3))
    with pytest.raises(ValueError, match="probabilities must be finite and >= 0"):
        core.choose_without_replacement(bits, 3, 1, np.array([0.5, np.nan, 0.5]))
    with pytest.raises(ValueError, match="probabilities must be finite and >= 0"):
        core.choose_without_replacement(bits, 3, 1, np.array([1.5, -0.5, 0.0]))
    with pytest.raises(TypeError, match="expected a numpy BitGenerator"):
        core.choose_without_replacement(np.random.default_rng(0), 4, 2)
    # a size past the population was allocated before it was refused (a MemoryError for 10^12 items)
    with pytest.raises(ValueError, match="cannot take 1000000000000 distinct items from 5"):
        core.choose_without_replacement(bits, 5, 10**12)


def test_cpp_order_draws_refuse_line_counts_that_are_not_whole_numbers():
    # numpy's forcecast truncated 1.7 lines to 1 and drew an order of one line
    bits = np.random.default_rng(0).bit_generator
    with pytest.raises(TypeError, match="counts must be integers .* got dtype float64"):
        core.draw_order_locations(bits, np.array([1.7, 2.0]), None, 10, 0)
    offsets, locations = core.draw_order_locations(bits, np.array([1, 2], np.int32), None, 10, 0)
    assert offsets.tolist() == [0, 1, 3] and len(set(locations[1:].tolist())) == 2
    with pytest.raises(TypeError, match="counts must be integers"):   # nor through the module's wrapper
        order_draws.draw_locations(np.random.default_rng(0), [1.7, 2.0], None, 10, 0)


PROFILES = {
    "uniform, 5 lines": {"lines_per_order": {"distribution": "shifted_poisson", "mean": 5.0, "shift": 1}},
    "zipf, random storage": {"lines_per_order": {"distribution": "negative_binomial", "mean": 4.0, "shift": 1,
                                                 "dispersion": 2.0},
                             "popularity": {"model": "zipf", "alpha": 1.2, "assignment": "random"}},
    "abc, long orders": {"lines_per_order": {"distribution": "fixed", "value": 30},
                         "popularity": {"model": "abc", "assignment": "nearest_depot",
                                        "classes": [{"share_of_items": 0.2, "share_of_picks": 0.8},
                                                    {"share_of_items": 0.8, "share_of_picks": 0.2}]}},
    "units drawn": {"units_per_line": {"distribution": "geometric", "mean": 2.0, "shift": 1},
                    "popularity": {"model": "zipf", "alpha": 1.0}},
}


def numpy_orders(sampler: OrderSampler, weights, n_orders: int, rng: np.random.Generator):
    """The draw as it was made before the C++ draws: numpy's choice once per order."""
    counts = draw_counts(sampler.lines, n_orders, rng, sampler.max_lines)
    return sampler._draw_orders(counts, weights, rng)


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_sampler_draws_are_numpys_draws(profile):
    sampler = OrderSampler(LAY, {"release": {"mode": "static", "orders": 40}, **PROFILES[profile]})
    for seed in range(5):
        weights = sampler.item_weights(np.random.default_rng(seed))
        rngs = [np.random.default_rng([seed, 1]) for _ in range(3)]
        want_locs, want_units = numpy_orders(sampler, weights, 40, rngs[0])
        locs, units = sampler.sample_given(weights, 40, rngs[1])
        offsets, flat_locs, flat_units = sampler.sample_given_flat(weights, 40, rngs[2])
        assert len(locs) == len(units) == 40 and np.array_equal(np.diff(offsets), [len(o) for o in want_locs])
        for got, want in ((locs, want_locs), (units, want_units)):
            assert all(g.dtype == w.dtype == np.int32 and np.array_equal(g, w) for g, w in zip(got, want))
        assert np.array_equal(flat_locs, np.concatenate(want_locs)) and flat_locs.dtype == np.int32
        assert np.array_equal(flat_units, np.concatenate(want_units)) and flat_units.dtype == np.int32
        assert rngs[0].bit_generator.state == rngs[1].bit_generator.state == rngs[2].bit_generator.state


def test_episodes_are_the_ones_numpy_draws(monkeypatch):
    """A whole episode's orders, and so every episode of every recorded figure, are as before the C++ draws."""
    lay = load_layout("ptg/medium")
    fast = PTGEnv(lay)
    slow = PTGEnv(lay)
    for seed in range(4):
        fast.reset(seed=seed)
        monkeypatch.setattr(orders, "native_draws_agree", lambda: False)
        slow.reset(seed=seed)
        monkeypatch.undo()
        assert len(fast.sim.orders_locs) == len(slow.sim.orders_locs) == 80
        assert all(np.array_equal(a, b) for a, b in zip(fast.sim.orders_locs, slow.sim.orders_locs))
        assert fast.sim.rng.bit_generator.state == slow.sim.rng.bit_generator.state


def test_the_agreement_check_holds_for_this_numpy():
    """If a numpy release changes choice's algorithm, this fails in CI (and users get numpy's draws, warned)."""
    assert order_draws._agreement_failure() is None and order_draws.native_draws_agree()


def test_draws_that_disagree_with_numpy_are_not_used(monkeypatch):
    def off_by_one(bits, population, size, p=None):
        return core.choose_without_replacement(bits, population, size, p) + 1

    monkeypatch.setattr(order_draws, "choose_without_replacement", off_by_one)
    order_draws.native_draws_agree.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="differ from numpy .* uniform choice of 7 from 7 .* drawn with numpy"):
            assert not order_draws.native_draws_agree()
        sampler = OrderSampler(LAY)
        a, b = np.random.default_rng(4), np.random.default_rng(4)
        locs, _ = sampler.sample_given(None, 10, a)
        want, _ = numpy_orders(sampler, None, 10, b)
        assert all(np.array_equal(x, y) for x, y in zip(locs, want))
    finally:
        monkeypatch.undo()
        order_draws.native_draws_agree.cache_clear()
    assert order_draws.native_draws_agree()
