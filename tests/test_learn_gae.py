"""GAE over macro-action transitions and the macro-action reward accumulation."""

import numpy as np
import pytest

pytest.importorskip("torch")

from warehouse.learn.buffers import KindBuffer  # noqa: E402
from warehouse.learn.gae import gae, link_chains  # noqa: E402


def test_gae_hand_computed_chain_in_any_order():
    # One agent, three macro actions; the last ends the episode (discount 0).
    rewards = np.array([1.0, 0.0, 2.0])
    discounts = np.array([0.9, 0.81, 0.0])        # gamma^1, gamma^2 with gamma = 0.9
    values = np.array([0.5, 0.4, 0.3])
    next_values = np.array([0.4, 0.3, 99.0])      # 99 must be ignored: terminal
    lam = 0.5
    # by hand:
    a2 = 2.0 - 0.3
    a1 = (0.0 + 0.81 * 0.3 - 0.4) + 0.81 * lam * a2
    a0 = (1.0 + 0.9 * 0.4 - 0.5) + 0.9 * lam * a1
    expected = np.array([a0, a1, a2])
    perm = np.array([2, 0, 1])   # buffers hold transitions in completion order, not chain order
    stream = np.zeros(3, np.int64)
    seq = np.array([1, 2, 3])[perm]
    nxt = link_chains(stream, seq)
    adv, ret = gae(rewards[perm], discounts[perm], values[perm], next_values[perm], nxt, lam)
    np.testing.assert_allclose(adv, expected[perm], rtol=1e-12)
    np.testing.assert_allclose(ret, expected[perm] + values[perm], rtol=1e-12)


def test_gae_two_streams_and_truncated_chain():
    # stream 0: seq 1,2 (2 continues beyond the batch: bootstrap only); stream 1: seq 5 alone.
    stream = np.array([0, 1, 0])
    seq = np.array([1, 5, 2])
    nxt = link_chains(stream, seq)
    assert nxt.tolist() == [2, -1, -1]
    r = np.array([1.0, 2.0, 3.0])
    d = np.array([0.5, 0.25, 0.5])
    v = np.array([1.0, 1.0, 1.0])
    nv = np.array([1.0, 4.0, 2.0])
    adv, _ = gae(r, d, v, nv, nxt, 1.0)
    a2 = 3.0 + 0.5 * 2.0 - 1.0
    assert adv[2] == pytest.approx(a2)
    assert adv[1] == pytest.approx(2.0 + 0.25 * 4.0 - 1.0)
    assert adv[0] == pytest.approx(1.0 + 0.5 * 1.0 - 1.0 + 0.5 * a2)


def test_gae_lambda_one_gives_discounted_returns():
    rng = np.random.default_rng(0)
    n = 6
    r = rng.normal(size=n)
    d = np.full(n, 0.9)
    d[-1] = 0.0
    v = rng.normal(size=n)
    nv = np.append(v[1:], 0.0)
    _, ret = gae(r, d, v, nv, link_chains(np.zeros(n, np.int64), np.arange(n)), 1.0)
    mc = np.zeros(n)
    acc = 0.0
    for j in reversed(range(n)):
        acc = r[j] + d[j] * acc
        mc[j] = acc
    np.testing.assert_allclose(ret, mc, rtol=1e-10)


def test_gae_lambda_zero_is_one_step_td():
    r, d, v, nv = np.array([1.0, 2.0]), np.array([0.9, 0.9]), np.array([0.3, 0.6]), np.array([0.6, 0.1])
    adv, _ = gae(r, d, v, nv, np.array([1, -1]), 0.0)
    np.testing.assert_allclose(adv, r + d * nv - v)


def test_macro_action_reward_is_discounted_over_its_duration():
    gamma = 0.9
    buf = KindBuffer(n_envs=2, n_agents=2, obs_dim=3, n_actions=4)
    obs = np.arange(2 * 2 * 3, dtype=np.float32).reshape(2, 2, 3)
    mask = np.ones((2, 2, 4), bool)
    choose = np.array([[True, False], [False, False]])
    buf.open_new(choose, obs, mask, np.full((2, 2), 3))
    active = np.array([True, True])
    for r in (1.0, 2.0, 3.0):   # three busy steps
        buf.accumulate(np.full((2, 2), r), gamma, active)
    ids, rets = buf.close(choose, obs + 100)
    assert rets.tolist() == pytest.approx([1.0 + 0.9 * 2.0 + 0.81 * 3.0])
    data = buf.take()
    assert data["discount"].tolist() == pytest.approx([0.9 ** 3])
    assert data["act"].tolist() == [3]
    np.testing.assert_array_equal(data["next_obs"][0], obs[0, 0] + 100)
    assert buf.take() is None


def test_episode_end_closes_as_terminal_and_inactive_envs_do_not_accumulate():
    buf = KindBuffer(n_envs=2, n_agents=1, obs_dim=1, n_actions=2)
    sel = np.array([[True], [True]])
    buf.open_new(sel, np.zeros((2, 1, 1), np.float32), np.ones((2, 1, 2), bool), np.ones((2, 1), int))
    buf.accumulate(np.ones((2, 1)), 0.5, np.array([True, False]))
    buf.close(sel, None)
    data = buf.take()
    assert data["reward"].tolist() == [1.0, 0.0]
    assert data["discount"].tolist() == [0.0, 0.0]
