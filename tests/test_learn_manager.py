"""The zone manager: goal masks, zone-restricted worker masks, reward aggregation (eq. 1)."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from toy_env import ToyEnv  # noqa: E402
from warehouse.learn.buffers import KindBuffer  # noqa: E402
from warehouse.learn.config import TrainConfig  # noqa: E402
from warehouse.learn.manager import ManagerBuffer, ZoneIndex, one_hot, restrict_to_zone, zone_distances, zone_mask  # noqa: E402
from warehouse.learn.model import EnvSpec, Learner  # noqa: E402

torch.set_num_threads(1)  # tiny networks: one thread avoids spin-waiting on a busy machine

# actions: 0 no-op, 1-2 delivery (zone 2 = n_zones), 3-4 zone 0, 5-6 zone 1
ACTION_ZONE = np.array([-1, 2, 2, 0, 0, 1, 1])


def test_zone_mask_holds_zones_with_a_valid_location_only():
    mask = np.array([[1, 0, 0, 0, 1, 0, 0],     # a zone-0 item
                     [1, 1, 0, 0, 0, 0, 1],     # delivery and a zone-1 item
                     [1, 0, 0, 0, 0, 0, 0]], bool)  # only the no-op: no zone at all
    zones = ZoneIndex(ACTION_ZONE, 3)
    assert zone_mask(mask, zones).tolist() == [[True, False, False], [False, True, True], [False, False, False]]


def one_hot_zones(action_zone, n_choices):
    """The zones as the [A, Z] one-hot table a matrix product would use (the reference for ZoneIndex)."""
    table = np.zeros((len(action_zone), n_choices), np.float32)
    located = action_zone >= 0
    table[np.flatnonzero(located), action_zone[located]] = 1.0
    return table


@pytest.mark.parametrize("seed", range(4))
def test_the_zone_index_agrees_with_the_one_hot_product_on_random_masks(seed):
    # Zones in no order, one zone with no location, masks of every density, stacked [E, W, A] as the model uses.
    rng = np.random.default_rng(seed)
    action_zone = np.r_[-1, rng.permutation(np.repeat(np.arange(6), rng.integers(1, 9, 6)))]
    action_zone[action_zone == 3] = 4          # zone 3 holds no location
    table, zones = one_hot_zones(action_zone, 7), ZoneIndex(action_zone, 7)
    mask = rng.random((5, 4, len(action_zone))) < rng.random((5, 4, 1))
    np.testing.assert_array_equal(zone_mask(mask, zones), (mask.astype(np.float32) @ table) > 0)
    dist = rng.random((20, len(action_zone))).astype(np.float32)
    flat = mask.reshape(20, -1)
    inside = flat[:, :, None] & (table[None] > 0)
    expect = np.where(inside, dist[:, :, None], np.float32(1.0)).min(1)
    got = zone_distances(dist, flat, zones)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, expect)


def test_worker_mask_is_env_mask_and_zone():
    mask = np.array([[1, 1, 0, 1, 1, 0, 1]], bool)
    out = restrict_to_zone(mask, ACTION_ZONE, np.array([0]))
    assert out.tolist() == [[False, False, False, True, True, False, False]]
    out = restrict_to_zone(mask, ACTION_ZONE, np.array([2]))
    assert out.tolist() == [[False, True, False, False, False, False, False]]
    out = restrict_to_zone(mask, ACTION_ZONE, np.array([2]), keep_noop=True)
    assert out.tolist() == [[True, True, False, False, False, False, False]]
    assert one_hot(np.array([2, -1]), 3).tolist() == [[0, 0, 1], [0, 0, 0]]


def test_manager_reward_is_the_sum_of_its_goals_returns():
    gamma = 0.9
    mgr = ManagerBuffer(gamma)
    buf = KindBuffer(n_envs=1, n_agents=2, obs_dim=1, n_actions=3)
    obs = np.zeros((1, 2, 1), np.float32)
    mask = np.ones((1, 2, 3), bool)
    act = np.ones((1, 2), int)
    active = np.array([True])
    both = np.array([[True, True]])
    a_only = np.array([[True, False]])
    zm = np.ones((2, 3), bool)

    r0 = mgr.decide(0, 0, np.array([0.0]), np.array([1, 2]), zm)          # t=0: goals for A and B
    buf.open_new(both, obs, mask, act, np.array([[r0, r0]]))
    for r in ([1.0, 1.0], [2.0, 2.0]):
        buf.accumulate(np.array([r]), gamma, active)
    r1 = mgr.decide(0, 2, np.array([2.0]), np.array([0, -1]), zm)          # t=2: A decides again
    ids, rets = buf.close(a_only, obs)
    mgr.add_rewards(ids, rets)
    buf.open_new(a_only, obs, mask, act, np.array([[r1, -1]]))
    buf.accumulate(np.array([[0.5, 3.0]]), gamma, active)
    assert mgr.take() is None                                              # B's goal is still running
    ids, rets = buf.close(np.array([[False, True]]), obs)                  # t=3: B's goal ends
    mgr.add_rewards(ids, rets)
    first = mgr.take()
    assert first["reward"].tolist() == pytest.approx([(1 + 0.9 * 2) + (1 + 0.9 * 2 + 0.81 * 3)])
    assert first["discount"].tolist() == pytest.approx([0.81])             # gamma^(2 - 0)
    assert first["next_obs"].tolist() == [[2.0]]
    assert first["zones"].tolist() == [[1, 2]]
    ids, rets = buf.close(np.ones((1, 2), bool), None)                     # the episode ends
    mgr.add_rewards(ids, rets)
    mgr.end_episode(0)
    second = mgr.take()
    assert second["reward"].tolist() == pytest.approx([0.5])
    assert second["discount"].tolist() == [0.0]
    assert len(mgr) == 0


@pytest.mark.parametrize("goal_noop", [True, False])
def test_hierarchical_act_gives_valid_zones_and_actions_inside_them(goal_noop):
    env = ToyEnv()
    model = Learner(TrainConfig(algo="hseac", goal_noop=goal_noop), EnvSpec.of(env))
    gen = np.random.default_rng(0)
    zones_seen = set()
    for ep in range(5):
        b = env.reset(seed=ep)
        while not b.done:
            obs = {k: b.obs[k][None] for k in env.kinds}
            mask = {k: (b.mask[k] != 0)[None] for k in env.kinds}
            dec = {k: b.deciding[k][None] for k in env.kinds}
            step = model.act(obs, mask, dec, lambda e: env.manager_obs(), gen)
            for k in env.kinds:
                z = step.zones[k][0]
                for i in range(env.n_agents[k]):
                    a = step.actions[k][0, i]
                    if not step.choosers[k][0, i]:
                        assert z[i] == -1 and a == 0
                        continue
                    zones_seen.add(int(z[i]))
                    in_zone = mask[k][0, i] & (env.action_zone[k] == z[i])
                    assert in_zone.any(), "the manager gave a zone without a valid location"
                    if goal_noop:
                        assert a == 0 or env.action_zone[k][a] == z[i]
                    else:
                        assert a != 0 and env.action_zone[k][a] == z[i]   # a location inside the goal
                    assert mask[k][0, i, a]
                    # the worker sees its goal as a one-hot after the env observation
                    row = list(step.rows[k][1]).index(i)
                    assert step.obs_rows[k][row, env.obs_dim[k] + z[i]] == 1.0
                    assert step.obs_rows[k][row, env.obs_dim[k]:].sum() == 1.0
                    assert step.mask_rows[k][row, a]
            acts = {k: step.actions[k][0] for k in env.kinds}
            b = env.step(acts)
    assert env.n_zones in zones_seen and len(zones_seen) > 2
