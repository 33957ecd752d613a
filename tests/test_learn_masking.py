"""Logit masking: a masked action is never sampled, and the valid ones keep softmax odds."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)  # tiny tensors: one thread avoids spin-waiting on a busy machine

from warehouse.learn.networks import masked_entropy, masked_log_probs, sample_masked  # noqa: E402


def test_masked_actions_are_never_sampled_even_with_huge_logits():
    rng = np.random.default_rng(0)
    rows, A, draws = 6, 9, 4000
    mask = rng.random((rows, A)) > 0.5
    mask[:, 0] = True
    logits = np.where(mask, 0.0, 50.0).astype(np.float32)   # the masked actions look best by far
    a = sample_masked(np.broadcast_to(logits, (draws, rows, A)), np.broadcast_to(mask, (draws, rows, A)), rng)
    counts = np.stack([np.bincount(a[:, r], minlength=A) for r in range(rows)])
    assert counts[~mask].sum() == 0
    for r in range(rows):   # valid actions: uniform here (equal logits), within 5 sigma
        p = 1.0 / mask[r].sum()
        sd = np.sqrt(draws * p * (1 - p))
        assert np.all(np.abs(counts[r, mask[r]] - draws * p) < 5 * sd + 1)


def test_greedy_never_takes_a_masked_action():
    logits = np.array([[9.0, 1.0, 2.0], [0.0, 5.0, 7.0]])
    mask = np.array([[True, True, False], [False, True, False]])
    assert sample_masked(logits, mask, np.random.default_rng(0), greedy=True).tolist() == [0, 1]


def test_sampling_follows_the_masked_softmax():
    rng = np.random.default_rng(1)
    logits = np.array([0.0, 1.0, 2.0, 3.0])
    mask = np.array([True, True, False, True])
    n = 40000
    a = sample_masked(np.broadcast_to(logits, (n, 4)), np.broadcast_to(mask, (n, 4)), rng)
    freq = np.bincount(a, minlength=4) / n
    p = torch.softmax(torch.tensor(logits).masked_fill(~torch.tensor(mask), float("-inf")), -1).numpy()
    assert freq[2] == 0
    np.testing.assert_allclose(freq, p, atol=0.01)


def test_log_probs_and_entropy_ignore_masked_actions():
    logits = torch.tensor([[5.0, 0.0, 0.0, -3.0]], requires_grad=True)
    mask = torch.tensor([[False, True, True, False]])
    lp = masked_log_probs(logits, mask)
    assert torch.isneginf(lp[0, 0]) and torch.isneginf(lp[0, 3])
    assert lp[0, 1].exp().item() == pytest.approx(0.5)
    ent = masked_entropy(lp, mask)
    assert ent.item() == pytest.approx(np.log(2.0))
    ent.sum().backward()
    assert torch.isfinite(logits.grad).all()


def test_flat_workers_without_the_noop_always_move_when_they_choose():
    from toy_env import ToyEnv
    from warehouse.errors import WarehouseError
    from warehouse.learn.config import TrainConfig
    from warehouse.learn.model import EnvSpec, Learner

    env = ToyEnv()
    rng = np.random.default_rng(0)
    counts = {}
    for worker_noop in (True, False):
        model = Learner(TrainConfig(algo="iac", worker_noop=worker_noop), EnvSpec.of(env))
        with torch.no_grad():   # the no-op would win most draws
            for kind in env.kinds:
                model.workers[kind].actor.biases[-1][..., 0] += 5.0
        waits = chosen = 0
        for ep in range(3):
            b = env.reset(seed=ep)
            while not b.done:
                step = model.act({k: b.obs[k][None] for k in env.kinds}, {k: (b.mask[k] != 0)[None] for k in env.kinds},
                                 {k: b.deciding[k][None] for k in env.kinds}, lambda e: env.manager_obs(), rng)
                for k in env.kinds:
                    acts = step.actions[k][0][step.choosers[k][0]]
                    waits += int((acts == 0).sum())
                    chosen += acts.size
                    assert not step.mask_rows[k][:, 0].any() if not worker_noop else step.mask_rows[k][:, 0].all()
                b = env.step({k: step.actions[k][0] for k in env.kinds})
        counts[worker_noop] = (waits, chosen)
    assert counts[True][0] > counts[True][1] // 2 and counts[False][0] == 0 and counts[False][1] > 0
    with pytest.raises(WarehouseError, match="goal_noop"):
        TrainConfig(algo="hiac", worker_noop=False)
