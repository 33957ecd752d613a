import numpy as np
import pytest

from warehouse.heuristics.random_policy import RandomPolicy


def _policy(seed=0):
    policy = RandomPolicy()
    policy.reset(None, seed=seed)
    return policy


def test_draws_are_uniform_over_allowed_actions_and_never_masked():
    mask = np.zeros((3, 7), np.int8)
    mask[:, 0] = 1
    mask[0, [2, 5]] = 1
    mask[2, 1:] = 1
    counts = np.zeros((3, 7))
    policy = _policy()
    draws = 30_000
    for _ in range(draws):
        actions = policy.act({}, {"agv": mask})["agv"]
        counts[np.arange(3), actions] += 1
    assert np.all(counts[mask == 0] == 0)
    freq = counts / draws
    assert np.allclose(freq[0, [0, 2, 5]], 1 / 3, atol=0.015)
    assert freq[1, 0] == 1.0
    assert np.allclose(freq[2], 1 / 7, atol=0.015)


def test_same_seed_same_actions():
    mask = np.ones((4, 50), np.int8)
    a, b = _policy(3), _policy(3)
    assert all(np.array_equal(a.act({}, {"k": mask})["k"], b.act({}, {"k": mask})["k"]) for _ in range(20))


def test_a_row_without_any_allowed_action_is_an_error():
    mask = np.zeros((2, 4), np.int8)
    mask[0, 0] = 1
    with pytest.raises(ValueError, match="no-op"):
        _policy().act({}, {"agv": mask})
