"""Actor-critic losses: IAC, SNAC, SEAC for workers, and the manager's loss.

Per agent i (reference SEAC, FACTS.md §5), averaging over that agent's own
transitions:
    L_i = -A * log pi_i(a|o) + c_v (R - V_i(o))^2 - c_H H(pi_i(.|o))
and SEAC adds, for every other agent k of the same kind (mean over k's data,
summed over k):
    lambda [ -w (R_k - V_i(o_k)) log pi_i(a_k|o_k) + c_v w (R_k - V_i(o_k))^2 ],
    w = pi_i(a_k|o_k) / pi_k(a_k|o_k), no gradient through w, no clipping.
SEAC evaluates every agent's network on the whole kind's batch in one stacked
pass ([members, N, ...]), which yields every pi_i(a_k|o_k) and V_i(o_k) at once.
IAC (a network per agent) groups each agent's transitions into a padded
[members, T, ...] batch; SNAC (one member) takes the whole batch.
"""

from __future__ import annotations

import torch

from warehouse.learn.networks import RowGroups, WorkerNets, masked_entropy, masked_log_probs


def seac_importance_weights(logp: torch.Tensor, member: torch.Tensor) -> torch.Tensor:
    """w[i, j] = pi_i(a_j|o_j) / pi_k(a_j|o_j) with k = member[j] (the agent that acted); no gradient.

    logp [M, N]: log pi_i(a_j | o_j) of every network i on every transition j.
    """
    own = logp[member, torch.arange(logp.shape[1])]
    return torch.exp(logp - own.unsqueeze(0)).detach()


def worker_loss(
    nets: WorkerNets,
    obs: torch.Tensor,      # float [N, d]
    act: torch.Tensor,      # long [N]
    mask: torch.Tensor,     # bool [N, A]
    adv: torch.Tensor,      # float [N] GAE advantages (own critic)
    ret: torch.Tensor,      # float [N] returns = A + V_own
    agent: torch.Tensor,    # long [N] agent index within its kind
    sharing: str,           # "independent" | "shared" | "seac"
    seac_lambda: float,
    entropy_coef: float,
    value_coef: float,
) -> tuple[torch.Tensor, dict[str, float]]:
    n = obs.shape[0]
    members = nets.members
    rows = torch.arange(n)
    member = agent if members > 1 else torch.zeros_like(agent)
    counts = torch.bincount(member, minlength=members).clamp(min=1).to(obs.dtype)
    per = 1.0 / counts[member]  # weight that turns sums into per-agent means
    stats: dict[str, float] = {}

    if sharing == "seac":
        x = obs.unsqueeze(0).expand(members, n, obs.shape[1])
        logp_all = masked_log_probs(nets.actor(x), mask.unsqueeze(0))          # [M, N, A]
        values = nets.value(x)                                                 # [M, N]
        logp = logp_all.gather(-1, act.view(1, n, 1).expand(members, n, 1)).squeeze(-1)  # [M, N]
        own_logp_all = logp_all[member, rows]
        own_logp = logp[member, rows]
        own_value = values[member, rows]
        other = torch.arange(members).unsqueeze(1) != member.unsqueeze(0)     # [M, N]
        w = seac_importance_weights(logp, member)
        diff = ret.unsqueeze(0) - values
        shared_pg = (other * per * (-w * diff.detach() * logp)).sum()
        shared_v = (other * per * (w * diff.pow(2))).sum()
        extra = seac_lambda * (shared_pg + value_coef * shared_v)
        stats["losses/seac_policy"] = float(shared_pg.detach()) / members
        stats["losses/seac_value"] = float(shared_v.detach()) / members
        stats["losses/seac_importance_weight"] = float(w[other].mean()) if bool(other.any()) else 1.0
    else:
        if members == 1:
            own_logits = nets.actor(obs.unsqueeze(0))[0]
            own_value = nets.value(obs.unsqueeze(0))[0]
        else:
            groups = RowGroups(member, members)
            padded = groups.pack(obs)   # actor and critic share one packing
            own_logits = groups.unpack(nets.actor(padded))
            own_value = groups.unpack(nets.critic(padded)).squeeze(-1)
        own_logp_all = masked_log_probs(own_logits, mask)
        own_logp = own_logp_all.gather(-1, act.view(n, 1)).squeeze(-1)
        extra = obs.new_zeros(())

    entropy = masked_entropy(own_logp_all, mask)
    pg = (per * (-adv * own_logp)).sum()
    vl = (per * (ret - own_value).pow(2)).sum()
    ent = (per * entropy).sum()
    loss = pg + value_coef * vl - entropy_coef * ent + extra
    stats["losses/policy"] = float(pg.detach()) / members
    stats["losses/value"] = float(vl.detach()) / members
    stats["losses/entropy"] = float(ent.detach()) / members
    return loss, stats


def manager_loss(
    logits: torch.Tensor,      # [B, W, Z]
    value: torch.Tensor,       # [B]
    zones: torch.Tensor,       # long [B, W]; -1 where the worker got no goal
    zone_mask: torch.Tensor,   # bool [B, W, Z]
    adv: torch.Tensor,
    ret: torch.Tensor,
    entropy_coef: float,
    value_coef: float,
) -> tuple[torch.Tensor, dict[str, float]]:
    """The manager's joint action is one zone per deciding worker: log pi = sum of heads."""
    chosen = zones >= 0
    safe_mask = zone_mask | ~chosen.unsqueeze(-1)   # unchosen heads: any mask, never used
    logp_all = masked_log_probs(logits, safe_mask)
    head_logp = logp_all.gather(-1, zones.clamp(min=0).unsqueeze(-1)).squeeze(-1)
    logp = torch.where(chosen, head_logp, torch.zeros_like(head_logp)).sum(-1)
    head_ent = masked_entropy(logp_all, safe_mask)
    ent = torch.where(chosen, head_ent, torch.zeros_like(head_ent)).sum() / chosen.sum().clamp(min=1)
    pg = -(adv * logp).mean()
    vl = (ret - value).pow(2).mean()
    loss = pg + value_coef * vl - entropy_coef * ent
    return loss, {"losses/manager_policy": float(pg.detach()), "losses/manager_value": float(vl.detach()),
                  "losses/manager_entropy": float(ent.detach())}


def manager_head_loss(
    logits: torch.Tensor,      # [N, Z]: the zone logits of the goal's worker's head at the goal's start
    value: torch.Tensor,       # [N]: that head's value
    zone: torch.Tensor,        # long [N]: the zone it was given
    zone_mask: torch.Tensor,   # bool [N, Z]: the zones it could have been given
    adv: torch.Tensor,
    ret: torch.Tensor,
    entropy_coef: float,
    value_coef: float,
) -> tuple[torch.Tensor, dict[str, float]]:
    """Per-worker credit: one transition per goal, each head trained on its own worker's goal returns."""
    logp_all = masked_log_probs(logits, zone_mask)
    logp = logp_all.gather(-1, zone.unsqueeze(-1)).squeeze(-1)
    ent = masked_entropy(logp_all, zone_mask).mean()
    pg = -(adv * logp).mean()
    vl = (ret - value).pow(2).mean()
    loss = pg + value_coef * vl - entropy_coef * ent
    return loss, {"losses/manager_policy": float(pg.detach()), "losses/manager_value": float(vl.detach()),
                  "losses/manager_entropy": float(ent.detach())}
