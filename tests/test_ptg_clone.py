"""PTGEnv.clone: a copy mid-episode plays on exactly as the original would, and leaves the original alone."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse.compile import load_layout
from warehouse.envs.ptg.env import PTGEnv
from warehouse.heuristics.coordinated_nearest import CoordinatedNearest

# Replenishment draws and Poisson arrivals: the generator is part of what a clone must copy.
LAYOUTS = ["layouts/ptg/medium.json", "layouts/examples/ptg-one-way-abc.json",
           "layouts/examples/ptg-three-zones-building.json"]


def record(env, policy, batch):
    """Play to the end; every step's observations, masks, rewards and clock."""
    steps = []
    while not batch.done:
        batch = env.step(policy.act(batch.obs, batch.mask))
        steps.append((batch.obs, batch.mask, batch.reward, batch.info["time_s"]))
    return steps, env.episode_summary()


def assert_same(a, b):
    assert len(a) == len(b)
    for (obs_a, mask_a, rew_a, t_a), (obs_b, mask_b, rew_b, t_b) in zip(a, b):
        assert t_a == t_b
        for k in obs_a:
            np.testing.assert_array_equal(obs_a[k], obs_b[k])
            np.testing.assert_array_equal(mask_a[k], mask_b[k])
            np.testing.assert_array_equal(rew_a[k], rew_b[k])


@pytest.mark.parametrize("path", LAYOUTS)
def test_clone_plays_the_same_episode_and_leaves_the_original_alone(path):
    env = PTGEnv(load_layout(path))
    policy = CoordinatedNearest()
    batch = env.reset(seed=7)
    policy.reset(env, seed=7)
    split = 40
    for _ in range(split):
        batch = env.step(policy.act(batch.obs, batch.mask))
    reference_env = PTGEnv(env.layout)
    ref_policy = CoordinatedNearest()
    ref_batch = reference_env.reset(seed=7)
    ref_policy.reset(reference_env, seed=7)
    for _ in range(split):
        ref_batch = reference_env.step(ref_policy.act(ref_batch.obs, ref_batch.mask))
    reference, ref_summary = record(reference_env, ref_policy, ref_batch)

    twin = env.clone()
    assert np.shares_memory(twin.sim.agv_loc, twin.sim.cur) and np.shares_memory(twin.sim.pk_tgt, twin.sim.tgt)
    assert not np.shares_memory(twin.sim.cur, env.sim.cur)
    twin_policy = CoordinatedNearest()
    twin_policy.reset(twin, seed=7)
    # The twin runs first, to the end: if it shared any state, the original would then play differently.
    twin_steps, twin_summary = record(twin, twin_policy, batch)
    steps, summary = record(env, policy, batch)
    assert_same(twin_steps, reference)
    assert_same(steps, reference)
    assert twin_summary == ref_summary == summary
    assert summary["lines"] > 0


@pytest.mark.parametrize("path", LAYOUTS[:2])
def test_a_clone_that_does_not_observe_plays_the_same_episode_without_observations(path):
    env = PTGEnv(load_layout(path))
    policy = CoordinatedNearest()
    batch = env.reset(seed=3)
    policy.reset(env, seed=3)
    for _ in range(25):
        batch = env.step(policy.act(batch.obs, batch.mask))
    runs = {}
    for observing in (True, False):
        twin = env.clone(observing=observing)
        player = CoordinatedNearest()
        player.reset(twin, seed=3)
        runs[observing] = record(twin, player, batch)
    (seen, seen_summary), (blind, blind_summary) = runs[True], runs[False]
    assert len(seen) == len(blind) and seen_summary == blind_summary and blind_summary["lines"] > 0
    for (obs_a, mask_a, rew_a, t_a), (obs_b, mask_b, rew_b, t_b) in zip(seen, blind):
        assert t_a == t_b and obs_b == {} and set(obs_a) == {"agv", "picker"}
        for k in ("agv", "picker"):
            np.testing.assert_array_equal(mask_a[k], mask_b[k])
            np.testing.assert_array_equal(rew_a[k], rew_b[k])
    assert env.observing and set(env.step(policy.act(batch.obs, batch.mask)).obs) == {"agv", "picker"}
