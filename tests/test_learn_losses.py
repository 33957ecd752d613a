"""Worker losses: SEAC (importance weights, shared-experience terms) against a per-agent loop."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)  # tiny tensors: one thread avoids spin-waiting on a busy machine

from warehouse.learn.losses import (manager_head_loss, manager_loss, seac_importance_weights,  # noqa: E402
                                   worker_loss)  # noqa: E402
from warehouse.learn.networks import RowGroups, WorkerNets, clip_per_member  # noqa: E402

M, D, A, N = 3, 5, 4, 14
ENT, VC = 0.01, 0.5


def _batch(seed=0):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(N, D, generator=g)
    mask = torch.rand(N, A, generator=g) > 0.4
    mask[:, 0] = True
    act = torch.stack([torch.multinomial(m.float(), 1, generator=g)[0] for m in mask])
    agent = torch.tensor([0, 1, 2, 0, 0, 1, 2, 2, 1, 0, 2, 1, 0, 0])
    adv = torch.randn(N, generator=g)
    ret = torch.randn(N, generator=g)
    return obs, act, mask, adv, ret, agent


def _mlp(net, i, x):
    """Member i of a StackedMLP, evaluated by hand (no bmm)."""
    last = len(net.weights) - 1
    for layer, (w, b) in enumerate(zip(net.weights, net.biases)):
        x = x @ w[i] + b[i, 0]
        if layer < last:
            x = torch.relu(x)
    return x


def _logp_i(nets, i, obs, mask):
    logits = _mlp(nets.actor, i, obs).masked_fill(~mask, float("-inf"))
    return torch.log_softmax(logits, -1)


def _reference_seac(nets, obs, act, mask, adv, ret, agent, lam):
    """Straight from FACTS.md §5: a Python loop over agents i and over the other agents k."""
    total = 0.0
    for i in range(M):
        own = agent == i
        lp_all = _logp_i(nets, i, obs[own], mask[own])
        lp = lp_all.gather(1, act[own, None])[:, 0]
        v = _mlp(nets.critic, i, obs[own])[:, 0]
        p = lp_all.exp()
        ent = -(torch.where(mask[own], p * torch.nan_to_num(lp_all, neginf=0.0), torch.zeros_like(p))).sum(1)
        loss = (-adv[own] * lp).mean() + VC * (ret[own] - v).pow(2).mean() - ENT * ent.mean()
        for k in range(M):
            if k == i:
                continue
            sel = agent == k
            lp_i = _logp_i(nets, i, obs[sel], mask[sel]).gather(1, act[sel, None])[:, 0]
            with torch.no_grad():
                lp_k = _logp_i(nets, k, obs[sel], mask[sel]).gather(1, act[sel, None])[:, 0]
                w = torch.exp(lp_i - lp_k)
            v_i = _mlp(nets.critic, i, obs[sel])[:, 0]
            loss = loss + lam * ((-w * (ret[sel] - v_i).detach() * lp_i).mean()
                                 + VC * (w * (ret[sel] - v_i).pow(2)).mean())
        total = total + loss
    return total


def _grads(nets):
    return [p.grad.clone() for p in nets.parameters()]


@pytest.mark.parametrize("lam", [1.0, 0.3])
def test_seac_loss_and_gradients_match_per_agent_loop(lam):
    torch.manual_seed(0)
    nets = WorkerNets(M, D, A, (8, 8))
    with torch.no_grad():   # break the tiny output init so that policies differ between agents
        for p in nets.parameters():
            p.add_(0.3 * torch.randn_like(p))
    batch = _batch()
    loss, stats = worker_loss(nets, *batch, sharing="seac", seac_lambda=lam, entropy_coef=ENT, value_coef=VC)
    loss.backward()
    g_batched = _grads(nets)
    nets.zero_grad()
    ref = _reference_seac(nets, *batch, lam=lam)
    ref.backward()
    assert loss.item() == pytest.approx(ref.item(), rel=1e-5)
    for a, b in zip(g_batched, _grads(nets)):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-6)


def test_seac_importance_weights_one_batched_pass():
    torch.manual_seed(1)
    nets = WorkerNets(M, D, A, (8,))
    with torch.no_grad():
        for p in nets.parameters():
            p.add_(0.5 * torch.randn_like(p))
    obs, act, mask, _, _, agent = _batch(1)
    x = obs.unsqueeze(0).expand(M, N, D)
    logp_all = torch.log_softmax(nets.actor(x).masked_fill(~mask, float("-inf")), -1)
    logp = logp_all.gather(-1, act.view(1, N, 1).expand(M, N, 1)).squeeze(-1)
    w = seac_importance_weights(logp, agent)
    assert not w.requires_grad
    for i in range(M):
        for j in range(N):
            k = int(agent[j])
            with torch.no_grad():
                p_i = _logp_i(nets, i, obs[j:j + 1], mask[j:j + 1])[0, act[j]].exp()
                p_k = _logp_i(nets, k, obs[j:j + 1], mask[j:j + 1])[0, act[j]].exp()
            assert float(w[i, j]) == pytest.approx(float(p_i / p_k), rel=1e-5)
        assert torch.allclose(w[i, agent == i], torch.ones(int((agent == i).sum())))


def test_seac_with_lambda_zero_equals_iac():
    torch.manual_seed(2)
    nets = WorkerNets(M, D, A, (8, 8))
    batch = _batch(2)
    l_seac, _ = worker_loss(nets, *batch, sharing="seac", seac_lambda=0.0, entropy_coef=ENT, value_coef=VC)
    l_seac.backward()
    g1 = _grads(nets)
    nets.zero_grad()
    l_iac, _ = worker_loss(nets, *batch, sharing="independent", seac_lambda=0.0, entropy_coef=ENT, value_coef=VC)
    l_iac.backward()
    assert l_seac.item() == pytest.approx(l_iac.item(), rel=1e-6)
    for a, b in zip(g1, _grads(nets)):
        torch.testing.assert_close(a, b)


def test_row_groups_run_each_row_through_its_member():
    torch.manual_seed(3)
    nets = WorkerNets(M, D, A, (8,))
    obs, _, _, _, _, agent = _batch(3)
    obs.requires_grad_(True)
    out = RowGroups(agent, M).run(nets.actor, obs)
    for j in range(N):
        torch.testing.assert_close(out[j], _mlp(nets.actor, int(agent[j]), obs[j]))
    # gradients flow back through the packing to the rows and to each row's own member only
    weight = torch.randn(out.shape, generator=torch.Generator().manual_seed(0))
    (out * weight).sum().backward()
    g_rows, g_w = obs.grad.clone(), nets.actor.weights[0].grad.clone()
    obs.grad = None
    nets.zero_grad()
    sum((_mlp(nets.actor, int(agent[j]), obs[j]) * weight[j]).sum() for j in range(N)).backward()
    torch.testing.assert_close(g_rows, obs.grad)
    torch.testing.assert_close(g_w, nets.actor.weights[0].grad)


def test_snac_is_one_network_over_all_transitions():
    torch.manual_seed(4)
    nets = WorkerNets(1, D, A, (8,))
    obs, act, mask, adv, ret, agent = _batch(4)
    loss, _ = worker_loss(nets, obs, act, mask, adv, ret, agent, "shared", 1.0, ENT, VC)
    lp_all = _logp_i(nets, 0, obs, mask)
    lp = lp_all.gather(1, act[:, None])[:, 0]
    v = _mlp(nets.critic, 0, obs)[:, 0]
    p = lp_all.exp()
    ent = -(torch.where(mask, p * torch.nan_to_num(lp_all, neginf=0.0), torch.zeros_like(p))).sum(1)
    ref = (-adv * lp).mean() + VC * (ret - v).pow(2).mean() - ENT * ent.mean()
    assert loss.item() == pytest.approx(ref.item(), rel=1e-5)


def test_gradients_are_finite_with_masked_actions():
    nets = WorkerNets(M, D, A, (8,))
    loss, _ = worker_loss(nets, *_batch(5), sharing="seac", seac_lambda=1.0, entropy_coef=ENT, value_coef=VC)
    loss.backward()
    assert all(torch.isfinite(p.grad).all() for p in nets.parameters())


def test_clip_per_member_clips_each_agent_separately():
    nets = WorkerNets(2, D, A, (8,))
    for p in nets.parameters():
        p.grad = torch.zeros_like(p)
        p.grad[0] = 10.0     # member 0: huge gradient
        p.grad[1] = 1e-4     # member 1: tiny, must be left alone
    before = [p.grad[1].clone() for p in nets.parameters()]
    clip_per_member([nets.actor, nets.critic], 0.5)
    norm0 = torch.sqrt(sum(p.grad[0].pow(2).sum() for p in nets.parameters()))
    assert float(norm0) == pytest.approx(0.5, rel=1e-4)
    for b, p in zip(before, nets.parameters()):
        torch.testing.assert_close(p.grad[1], b)


def test_manager_loss_sums_heads_of_deciding_workers_only():
    torch.manual_seed(6)
    B, W, Z = 4, 3, 5
    logits = torch.randn(B, W, Z, requires_grad=True)
    value = torch.randn(B, requires_grad=True)
    zmask = torch.rand(B, W, Z) > 0.3
    zmask[..., 1] = True
    zones = torch.tensor([[1, -1, 1], [-1, -1, 1], [1, 1, 1], [1, -1, -1]])
    zmask[1, 0] = False        # a non-deciding head with an all-false mask must not give nan
    adv, ret = torch.randn(B), torch.randn(B)
    loss, stats = manager_loss(logits, value, zones, zmask, adv, ret, 0.0, 0.5)
    loss.backward()
    assert torch.isfinite(logits.grad).all()
    lp = torch.log_softmax(logits.detach().masked_fill(~zmask, float("-inf")), -1)
    ref_logp = torch.stack([sum(lp[b, w, zones[b, w]] for w in range(W) if zones[b, w] >= 0) for b in range(B)])
    ref = -(adv * ref_logp).mean() + 0.5 * (ret - value.detach()).pow(2).mean()
    assert loss.item() == pytest.approx(ref.item(), rel=1e-5)
    assert torch.all(logits.grad[zones < 0] == 0)


def test_manager_head_loss_is_the_actor_critic_loss_of_each_goal():
    torch.manual_seed(8)
    N, Z = 5, 4
    logits = torch.randn(N, Z, requires_grad=True)
    value = torch.randn(N, requires_grad=True)
    zone = torch.tensor([1, 3, 0, 2, 1])
    zmask = torch.rand(N, Z) > 0.4
    zmask[torch.arange(N), zone] = True
    adv, ret = torch.randn(N), torch.randn(N)
    loss, stats = manager_head_loss(logits, value, zone, zmask, adv, ret, 0.0, 0.5)
    loss.backward()
    lp = torch.log_softmax(logits.detach().masked_fill(~zmask, float("-inf")), -1)
    ref = -(adv * lp[torch.arange(N), zone]).mean() + 0.5 * (ret - value.detach()).pow(2).mean()
    assert loss.item() == pytest.approx(ref.item(), rel=1e-5)
    assert torch.all(logits.grad[~zmask] == 0)   # masked zones get no gradient
    choice = zmask.sum(-1) > 1                   # a head with one allowed zone has nothing to learn
    assert choice.any() and torch.all(logits.grad[choice][zmask[choice]] != 0)


def test_row_groups_take_numpy_rows_when_acting():
    torch.manual_seed(7)
    nets = WorkerNets(M, D, A, (8, 8))
    member = np.array([2, 0, 2, 1, 2])
    x = np.random.default_rng(0).normal(size=(5, D)).astype(np.float32)
    with torch.no_grad():
        out = RowGroups(member, M).run(nets.actor, x)
    assert isinstance(out, np.ndarray) and out.shape == (5, A)
    for j, m in enumerate(member.tolist()):
        torch.testing.assert_close(torch.from_numpy(out[j]), _mlp(nets.actor, m, torch.from_numpy(x[j])).detach())


def test_stacked_mlp_runs_the_weights_a_state_dict_loads():
    torch.manual_seed(8)
    a, b = WorkerNets(M, D, A, (8, 8)), WorkerNets(M, D, A, (8, 8))
    x = torch.randn(M, 4, D)
    assert not torch.allclose(a.actor(x), b.actor(x))
    b.load_state_dict(a.state_dict())
    torch.testing.assert_close(b.actor(x), a.actor(x))
