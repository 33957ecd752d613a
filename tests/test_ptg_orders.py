"""Order sampling from profiles; pick-time noise; parameter resolution."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.envs.ptg.env import PTGEnv
from warehouse.envs.ptg.orders import (
    OrderSampler,
    count_cap,
    draw_counts,
    popularity_weights,
)
from warehouse.envs.ptg.params import params_from_layout
from warehouse.envs.ptg.testing import aisle_ascii, ptg_from_ascii

LAY = ptg_from_ascii(aisle_ascii(4, 10), n_agvs=2, n_pickers=1, levels=2)


@pytest.mark.parametrize("dist,mean", [
    ({"distribution": "fixed", "value": 3}, 3.0),
    ({"distribution": "shifted_poisson", "mean": 5.0, "shift": 1}, 5.0),
    ({"distribution": "negative_binomial", "mean": 4.0, "shift": 1, "dispersion": 2.0}, 4.0),
    ({"distribution": "geometric", "mean": 3.0, "shift": 1}, 3.0),
    ({"distribution": "empirical", "values": [1, 2, 6], "weights": [1, 1, 2]}, 3.75),
])
def test_count_distributions(dist, mean):
    rng = np.random.default_rng(0)
    cap = count_cap(dist)
    x = draw_counts(dist, 20000, rng, cap)
    assert x.min() >= 1 and x.max() <= cap
    assert x.mean() == pytest.approx(mean, rel=0.03)


def test_cap_from_profile_max_and_item_count():
    assert count_cap({"distribution": "shifted_poisson", "mean": 5.0, "max": 7}) == 7
    assert count_cap({"distribution": "fixed", "value": 50}, limit=10) == 10


def test_orders_are_distinct_item_locations():
    s = OrderSampler(LAY)
    locs, units = s.sample(200, np.random.default_rng(1))
    assert len(locs) == 200
    for o, u in zip(locs, units):
        assert o.size == u.size and len(set(o.tolist())) == o.size
        assert o.min() >= LAY.n_delivery and o.max() < LAY.n_locations and (u == 1).all()
    assert np.mean([o.size for o in locs]) == pytest.approx(5.0, rel=0.1)


def test_popularity_models():
    rng = np.random.default_rng(2)
    assert popularity_weights(LAY, {"model": "uniform"}, rng) is None
    w = popularity_weights(LAY, {"model": "zipf", "alpha": 1.0}, rng)
    assert w.sum() == pytest.approx(1.0) and w.max() / w.min() == pytest.approx(LAY.n_items)
    abc = {"model": "abc", "classes": [{"share_of_items": 0.2, "share_of_picks": 0.8},
                                      {"share_of_items": 0.8, "share_of_picks": 0.2}]}
    w = popularity_weights(LAY, abc, rng)
    top = np.sort(w)[::-1][: int(0.2 * LAY.n_items)]
    assert top.sum() == pytest.approx(0.8)
    near = popularity_weights(LAY, {"model": "zipf", "alpha": 1.0, "assignment": "nearest_depot"}, rng)
    d = LAY.location_distance(np.arange(LAY.n_delivery, LAY.n_locations), 0)
    assert d[np.argmax(near)] == d.min()


def test_zipf_orders_favour_popular_items():
    prof = {"lines_per_order": {"distribution": "fixed", "value": 2},
            "popularity": {"model": "zipf", "alpha": 1.5, "assignment": "nearest_depot"},
            "release": {"mode": "static", "orders": 500}}
    locs, _ = OrderSampler(LAY, prof).sample(500, np.random.default_rng(3))
    counts = np.bincount(np.concatenate(locs), minlength=LAY.n_locations)
    assert counts.max() > 50  # uniform would give about 1000 / 160 ~ 6 per location


def test_pick_time_noise_is_seeded():
    env = PTGEnv(LAY, n_orders=6)
    assert env.params.noise == "none"
    from dataclasses import replace
    for kind in ("normal", "lognormal", "uniform"):
        env.params = replace(env.params, noise=kind, noise_cv=0.3)
        env.sim.p = env.params
        env.reset(seed=0)
        d = [env.sim.pick_duration(1) for _ in range(2000)]
        assert np.mean(d) == pytest.approx(8.0, rel=0.05) and np.std(d) / 8.0 == pytest.approx(0.3, rel=0.15)
        env.reset(seed=0)
        assert [env.sim.pick_duration(1) for _ in range(5)] == d[:5]


def test_params_from_layout_and_overrides():
    p = params_from_layout(LAY)
    assert (p.n_agvs, p.n_pickers, p.agv_speed, p.picker_speed, p.pick_s, p.depot_s) == (2, 1, 2.0, 1.0, 8.0, 30.0)
    q = params_from_layout(LAY, pick_s=5.0)
    assert q.pick_s == 5.0
    with pytest.raises(TypeError, match="unknown PTG parameter"):
        params_from_layout(LAY, warp=9)
    assert params_from_layout(LAY, noise="uniform", noise_cv=0.57).noise_cv == 0.57   # spans [0.01, 1.99] x base
    with pytest.raises(ValueError, match="cv 0.6 would draw negative pick times.*use lognormal"):
        params_from_layout(LAY, noise="uniform", noise_cv=0.6)
    with pytest.raises(ValueError, match="noise_cv must be a finite number >= 0, got -0.1"):
        params_from_layout(LAY, noise="normal", noise_cv=-0.1)
    assert params_from_layout(LAY, noise="normal", noise_cv=0.5).noise_cv == 0.5   # mean +0.4%, cv 0.49
    with pytest.raises(ValueError, match="normal takes cv up to 0.5; use lognormal"):   # clamped draws: cv 1 = mean +8%
        params_from_layout(LAY, noise="normal", noise_cv=1.0)


def test_per_unit_pick_time():
    env = PTGEnv(LAY, pick_unit_s=2.0)
    env.reset(seed=0)
    assert env.sim.pick_duration(1) == 8.0 and env.sim.pick_duration(4) == 14.0


def _run(env, seed=0):
    from warehouse.heuristics.pick_dont_move import PickDontMove
    pol = PickDontMove()
    b = env.reset(seed=seed)
    pol.reset(env, seed)
    while not b.done:
        b = env.step(pol.act(b.obs, b.mask))
    return b.info["episode"]


def test_poisson_release():
    prof = {"lines_per_order": {"distribution": "fixed", "value": 2}, "popularity": {"model": "uniform"},
            "release": {"mode": "poisson", "rate_per_hour": 60.0, "initial": 1}}
    env = PTGEnv(LAY, n_orders=8, order_profile=prof)
    b = env.reset(seed=3)
    rel = env.sim.release_t
    assert rel[0] == 0 and np.all(np.diff(rel) > 0) and rel[1:].mean() == pytest.approx(270, rel=0.8)
    # Only one order at t = 0: the second AGV waits without one (not deciding).
    assert b.deciding["agv"].tolist() == [True, False] and env.sim.agv_order.tolist() == [0, -1]
    ep = _run(env, 3)
    assert ep["orders"] == 8 and ep["duration_s"] > rel[-1]
    assert np.all(env.sim.order_done_t >= rel)


def test_replenishment_blocks_locations():
    prof = {"lines_per_order": {"distribution": "fixed", "value": 3}, "popularity": {"model": "uniform"},
            "release": {"mode": "static", "orders": 10},
            "replenishment": {"probability_per_pick": 1.0, "duration_s": 100.0}}
    base = _run(PTGEnv(LAY, n_orders=10), 4)
    env = PTGEnv(LAY, n_orders=10, order_profile=prof)
    ep = _run(env, 4)
    assert ep["replenishments"] == ep["lines"] == 30
    assert base["replenishments"] == 0 and base["replenish_wait_s"] == 0
    assert ep["orders"] == 10
    # Every location picked twice waits for the refill in between.
    twice = sum(np.bincount(np.concatenate(env.sim.orders_locs)) > 1)
    assert (ep["replenish_wait_s"] > 0) == (twice > 0)
