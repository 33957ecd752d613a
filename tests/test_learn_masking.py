"""Logit masking: a masked action is never sampled, and the valid ones keep softmax odds."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)  # tiny tensors: one thread avoids spin-waiting on a busy machine

from warehouse.learn.networks import masked_entropy, masked_log_probs, sample_masked  # noqa: E402


def test_masked_actions_are_never_sampled_even_with_huge_logits():
    g = torch.Generator().manual_seed(0)
    rows, A, draws = 6, 9, 4000
    mask = torch.rand(rows, A, generator=g) > 0.5
    mask[:, 0] = True
    logits = torch.where(mask, torch.zeros(rows, A), torch.full((rows, A), 50.0))  # masked ones most attractive
    counts = torch.zeros(rows, A)
    for _ in range(draws // 100):
        a = sample_masked(logits.expand(100, rows, A), mask.expand(100, rows, A), g)   # [100, rows]
        counts += torch.nn.functional.one_hot(a, A).sum(0).float()
    assert counts[~mask].sum() == 0
    # valid actions: uniform here (equal logits), within 5 sigma
    for r in range(rows):
        valid = mask[r]
        p = 1.0 / valid.sum()
        sd = float(torch.sqrt(draws * p * (1 - p)))
        assert torch.all((counts[r, valid] - draws * p).abs() < 5 * sd + 1)


def test_sampling_follows_the_masked_softmax():
    g = torch.Generator().manual_seed(1)
    logits = torch.tensor([[0.0, 1.0, 2.0, 3.0]])
    mask = torch.tensor([[True, True, False, True]])
    n = 20000
    a = sample_masked(logits.expand(n, 4), mask.expand(n, 4), g)
    freq = torch.bincount(a, minlength=4).float() / n
    p = torch.softmax(logits.masked_fill(~mask, float("-inf")), -1)[0]
    assert freq[2] == 0
    assert torch.allclose(freq, p, atol=0.015)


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
