"""Networks: stacked per-agent MLPs (one bmm per layer for all agents) and the manager.

A ``StackedMLP`` holds ``members`` independent MLPs as stacked weight tensors
``[members, in, out]``: IAC/SEAC use one member per agent of a kind, SNAC one
member per kind. Every call takes ``x [members, batch, in]`` and runs all members
at once, so the cost of acting or learning does not grow with a Python loop over
agents. Adam is elementwise, so one optimiser over stacked weights equals one
optimiser per agent; gradient clipping is done per member (``clip_per_member``).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

NEG_INF = float("-inf")


class StackedMLP(nn.Module):
    """``members`` MLPs ``in -> hidden... -> out`` with ReLU, orthogonal init."""

    def __init__(self, members: int, sizes: list[int], out_gain: float):
        super().__init__()
        self.members = members
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        n_layers = len(sizes) - 1
        for layer, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            gain = out_gain if layer == n_layers - 1 else math.sqrt(2.0)
            w = torch.empty(members, fan_in, fan_out)
            for m in range(members):
                nn.init.orthogonal_(w[m], gain=gain)
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.zeros(members, 1, fan_out)))
        # Iterating a ParameterList costs about 10 us per element (string-keyed lookups), a third of a
        # small forward pass; the Parameter objects never change (load_state_dict copies in place).
        self._layers = tuple(zip(self.weights, self.biases))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self._layers) - 1
        for layer, (w, b) in enumerate(self._layers):
            x = torch.baddbmm(b, x, w)
            if layer < last:
                x = torch.relu(x)
        return x


class RowGroups:
    """Rows of a batch grouped by member, laid out as a padded ``[members, T, ...]`` batch.

    Row j goes to slot ``(member[j], pos[j])``; T is the most rows of one member. One
    grouping serves every network run on the same rows (actor and critic, a manager head
    and its value), so the packing bookkeeping is paid once, not per call. Works for
    training (autograd flows through ``pack`` and ``unpack``) and acting alike.
    """

    def __init__(self, member: torch.Tensor | np.ndarray, members: int):
        # index bookkeeping in numpy: acting batches are a handful of rows, where torch's per-op cost dominates
        member = np.asarray(member, dtype=np.int64)
        counts = np.bincount(member, minlength=members)
        order = np.argsort(member, kind="stable")
        pos = np.empty_like(member)
        pos[order] = np.arange(len(member)) - (np.cumsum(counts) - counts)[member[order]]
        self.members, self.slots = members, max(int(counts.max()) if len(member) else 0, 1)
        self.member, self.pos = member, pos
        self._index = (torch.from_numpy(member), torch.from_numpy(pos))

    def pack(self, x: torch.Tensor | np.ndarray) -> torch.Tensor:
        """x [N, d] -> [members, T, d], zeros in the unused slots."""
        if isinstance(x, np.ndarray):
            padded = np.zeros((self.members, self.slots, x.shape[-1]), x.dtype)
            padded[self.member, self.pos] = x
            return torch.from_numpy(padded)
        padded = x.new_zeros(self.members, self.slots, x.shape[-1])
        padded[self._index] = x
        return padded

    def unpack(self, y: torch.Tensor) -> torch.Tensor:
        """[members, T, out] -> [N, out] in the rows' order."""
        return y[self._index]

    def run(self, module: nn.Module, x: torch.Tensor | np.ndarray) -> torch.Tensor | np.ndarray:
        """Row j through member[j]'s network: [N, d] -> [N, out]; numpy rows (acting, no autograd) give
        numpy out, unpacked by numpy's fancy indexing (several times cheaper than torch's on tiny arrays)."""
        y = module(self.pack(x))
        return y.numpy()[self.member, self.pos] if isinstance(x, np.ndarray) else self.unpack(y)


def clip_per_member(modules: list[StackedMLP], max_norm: float) -> torch.Tensor:
    """Clip the gradient norm of each member (actor + critic of one agent) to max_norm.

    Returns the per-member norms before clipping. Same rule as
    ``clip_grad_norm_`` applied to every agent's parameters separately.
    """
    grads = [p.grad for m in modules for p in m.parameters() if p.grad is not None]
    members = modules[0].members
    sq = torch.zeros(members)
    for g in grads:
        sq += g.reshape(members, -1).pow(2).sum(1)
    norms = sq.sqrt()
    scale = (max_norm / (norms + 1e-6)).clamp(max=1.0)
    for g in grads:
        g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))
    return norms


def add_gated_terms(logits, gates, d):
    """``logits + g_1 d + g_2 sqrt(d) + g_3 d^2`` per action (or zone): logits and d [..., n], gates [..., 3];
    numpy or torch alike (summed left to right, as the actor and the zone heads always have)."""
    return logits + gates[..., 0:1] * d + gates[..., 1:2] * d ** 0.5 + gates[..., 2:3] * (d * d)


class DistanceActor(nn.Module):
    """An actor whose logits also score each action by its travel distance from the agent.

    Input rows are ``[observation..., position id]``. The trunk reads the observation; its
    head gives the plain per-action logits and K gate values u(o); the distance d_a of
    action a from the agent's position (``table[position, a]``, in [0, 1]) adds
    ``u_1 d_a + u_2 sqrt(d_a) + u_3 d_a^2``. So "go near" (or far, or near only when
    loaded) is a few weights that every action shares, not one learnt per output unit.
    Starts like the plain actor: the gates begin near 0.

    ``channels``: rows are ``[observation..., c^1_1..c^1_A, ..., c^n_1..c^n_A, position id]`` with that many
    more per-action quantities (the coordination quantity of warehouse.envs.ptg.coordination, in
    [0, 1]; the lookahead gains of ``RolloutCN.candidate_gains``, scaled), each scored by three gates
    of its own the same way; the trunk does not read them. ``coordination=True`` is one channel.
    """

    BASIS = 3

    def __init__(self, members: int, obs_dim: int, n_actions: int, hidden: tuple[int, ...], table_shape,
                 coordination: bool = False, channels: int | None = None, slot_of_action: np.ndarray | None = None):
        super().__init__()
        self.members, self.n_actions = members, n_actions
        self.channels = int(coordination) if channels is None else int(channels)
        self.tail = 1 + self.channels * n_actions   # columns after the observation
        self.trunk = StackedMLP(members, [obs_dim, *hidden], out_gain=math.sqrt(2.0))
        n_gates = self.BASIS * (1 + self.channels)
        # With zone slots the head's plain logits are per slot (SlotActor), spread to the actions before the
        # per-action distance terms; the gates follow the plain logits either way.
        self.slots = None if slot_of_action is None else torch.as_tensor(np.asarray(slot_of_action, np.int64))
        self.n_logits = n_actions if self.slots is None else int(self.slots.max()) + 1
        self.head = StackedMLP(members, [hidden[-1], self.n_logits + n_gates], out_gain=0.01)
        self.register_buffer("basis", torch.zeros(*table_shape, self.BASIS))   # filled by set_table / a state dict

    def set_table(self, table: np.ndarray) -> None:
        d = torch.as_tensor(np.asarray(table, np.float32))
        self.basis.copy_(torch.stack([d, d.sqrt(), d * d], -1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        position = x[..., -1].long()
        out = self.head(torch.relu(self.trunk(x[..., :-self.tail])))
        A, K = self.n_actions, self.BASIS
        logits, gates = out[..., :self.n_logits], out[..., self.n_logits:]
        if self.slots is not None:
            logits = logits[..., self.slots]
        logits = logits + (self.basis[position] * gates[..., :K].unsqueeze(-2)).sum(-1)
        for c in range(self.channels):   # channel c: the c-th block of A columns after the observation
            start = x.shape[-1] - self.tail + c * A
            logits = add_gated_terms(logits, gates[..., K * (1 + c):K * (2 + c)], x[..., start:start + A])
        return logits


class SlotActor(nn.Module):
    """A plain actor whose outputs are places within a zone (``manager.zone_slots``): action a's logit is
    output ``slot_of_action[a]``, so the k-th location of every zone shares one output unit and the worker,
    told its zone by the goal one-hot, learns "which place in my zone" once for all zones."""

    def __init__(self, members: int, sizes: list[int], slot_of_action: np.ndarray):
        super().__init__()
        self.slots = torch.as_tensor(np.asarray(slot_of_action, np.int64))
        self.net = StackedMLP(members, [*sizes, int(self.slots.max()) + 1], out_gain=0.01)
        self.members = members

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)[..., self.slots]


class DropPosition(nn.Module):
    """A network that reads rows without their last ``tail`` columns (what only a DistanceActor uses)."""

    def __init__(self, net: StackedMLP, tail: int = 1):
        super().__init__()
        self.net, self.members, self.tail = net, net.members, tail

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x[..., :-self.tail])


class WorkerNets(nn.Module):
    """Actor and critic of every agent of one kind (separate networks, as in the paper).

    ``distance_table_shape``: the actor is a ``DistanceActor`` and rows end with a position id
    (after ``channels`` blocks of per-action quantities: coordination, lookahead gains).
    ``slot_of_action`` (zone slots, h*): the actor's plain logits are one per place within a zone
    (``SlotActor``), not one per location.
    """

    def __init__(self, members: int, obs_dim: int, n_actions: int, hidden: tuple[int, ...],
                 distance_table_shape: tuple[int, int] | None = None, channels: int = 0,
                 slot_of_action: np.ndarray | None = None):
        super().__init__()
        self.members = members
        if distance_table_shape is None:   # actor first, then critic: the order of the random init
            self.actor = (StackedMLP(members, [obs_dim, *hidden, n_actions], out_gain=0.01) if slot_of_action is None
                          else SlotActor(members, [obs_dim, *hidden], slot_of_action))
            self.critic = StackedMLP(members, [obs_dim, *hidden, 1], out_gain=1.0)
        else:
            self.actor = DistanceActor(members, obs_dim, n_actions, hidden, distance_table_shape, channels=channels,
                                       slot_of_action=slot_of_action)
            self.critic = DropPosition(StackedMLP(members, [obs_dim, *hidden, 1], out_gain=1.0), self.actor.tail)

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x).squeeze(-1)


class ManagerNet(nn.Module):
    """Multi-headed manager: a 3x128 ReLU trunk over the manager observation, one zone head per worker.

    Plain heads (the paper's): a linear zone head per worker and a value head on the trunk.
    Worker-aware heads (``worker_obs = {kind: (n_agents, obs_dim)}``): the head of worker i
    reads the trunk's features *and* worker i's own observation, through a 64-unit ReLU layer
    (stacked per worker, as the workers' networks are), and so does its value. A plain head
    must find its worker's position among every agent's in the trunk; a worker-aware head has
    it at hand. Worker-aware heads go with per-worker credit (their values are per worker).

    ``zone_distances``: a worker-aware head also reads the distance from its worker to the
    nearest valid location of each zone (``manager.zone_distances``), and adds to zone z's
    logit ``g_1 d_z + g_2 sqrt(d_z) + g_3 d_z^2`` with gates g from the head, as the
    workers' ``DistanceActor`` does per location; ``zone_logits`` applies them. With
    ``zone_channels = 2`` a second per-zone quantity (zone coordination, ``Learner.zone_distance_rows``)
    follows the distances in the input and gets three gates of its own.
    """

    BASIS = DistanceActor.BASIS

    def __init__(self, obs_dim: int, n_workers: int, n_choices: int, hidden: tuple[int, ...],
                 per_worker_values: bool = False, worker_obs: dict[str, tuple[int, int]] | None = None,
                 head_hidden: int = 64, zone_distances: bool = False, zone_channels: int = 1):
        super().__init__()
        layers: list[nn.Module] = []
        fan_in = obs_dim
        for h in hidden:
            lin = nn.Linear(fan_in, h)
            nn.init.orthogonal_(lin.weight, gain=math.sqrt(2.0))
            nn.init.zeros_(lin.bias)
            layers += [lin, nn.ReLU()]
            fan_in = h
        self.trunk = nn.Sequential(*layers)
        self.n_workers, self.n_choices = n_workers, n_choices
        self.worker_aware = worker_obs is not None
        self.zone_distances = zone_distances
        self.zone_channels = zone_channels if zone_distances else 0
        if zone_distances and not self.worker_aware:
            raise ValueError("zone distances need worker-aware heads")
        if self.worker_aware:
            extra_in = n_choices * self.zone_channels
            extra_out = self.BASIS * self.zone_channels
            self.kind_heads = nn.ModuleDict({
                k: StackedMLP(n, [fan_in + d + extra_in, head_hidden, n_choices + extra_out], 0.01)
                for k, (n, d) in worker_obs.items()})
            self.kind_values = nn.ModuleDict({k: StackedMLP(n, [fan_in + d + extra_in, head_hidden, 1], 1.0)
                                              for k, (n, d) in worker_obs.items()})
            return
        self.heads = nn.Linear(fan_in, n_workers * n_choices)
        nn.init.orthogonal_(self.heads.weight, gain=0.01)
        nn.init.zeros_(self.heads.bias)
        # joint credit: one value of the summed (eq. 1) return; per-worker credit: one value per head
        self.value_head = nn.Linear(fan_in, n_workers if per_worker_values else 1)
        nn.init.orthogonal_(self.value_head.weight, gain=1.0)
        nn.init.zeros_(self.value_head.bias)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Plain heads: x [B, obs] -> (zone logits [B, n_workers, n_choices], value [B] or [B, n_workers])."""
        h = self.trunk(x)
        logits = self.heads(h).view(-1, self.n_workers, self.n_choices)
        return logits, self.value_head(h).squeeze(-1)

    # Worker-aware heads take [trunk features, the worker's normalised observation (, its zone distances)]
    # (model.py, trainer.py).

    def zone_logits(self, out, zone_dist):
        """A worker-aware head's output [N, Z (+ BASIS gates)] -> zone logits [N, Z]; numpy or torch alike.
        ``zone_dist`` [N, Z] in [0, 1] is used only with zone distances."""
        if not self.zone_distances:
            return out
        z, K = self.n_choices, self.BASIS
        logits = out[..., :z]
        for c in range(self.zone_channels):   # channel c: zone_dist[..., cZ:(c+1)Z], gates after the logits
            g = z + c * K
            logits = add_gated_terms(logits, out[..., g:g + K], zone_dist[..., c * z:(c + 1) * z])
        return logits


class RunningNorm(nn.Module):
    """Running mean/variance of observation features; state lives in buffers (checkpointed)."""

    def __init__(self, dim: int, enabled: bool = True, clip: float = 10.0):
        super().__init__()
        self.enabled, self.clip = enabled, clip
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))

    def update(self, x) -> None:
        """Chan et al.'s parallel update with a batch x [N, dim] (numpy)."""
        if not self.enabled or len(x) == 0:
            return
        self._cache = None
        x = torch.as_tensor(x, dtype=torch.float64)
        n = float(x.shape[0])
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        tot = self.count + n
        delta = b_mean - self.mean
        self.mean += delta * n / tot
        m2 = self.var * self.count + b_var * n + delta.pow(2) * self.count * n / tot
        self.var.copy_(m2 / tot)
        self.count.fill_(float(tot))

    def _load_from_state_dict(self, *args, **kwargs):
        self._cache = None
        return super()._load_from_state_dict(*args, **kwargs)

    def __call__(self, x):
        """Normalise numpy x [..., dim] (float32 out); identity before the first update."""
        if not self.enabled or float(self.count) == 0.0:
            return x
        if getattr(self, "_cache", None) is None:
            self._cache = (self.mean.numpy().astype(np.float32),
                           (1.0 / np.sqrt(self.var.numpy() + 1e-8)).astype(np.float32))
        mean, inv_std = self._cache
        out = (x - mean) * inv_std
        np.clip(out, -self.clip, self.clip, out=out)
        return out


# ---- masked categorical helpers (logit masking: a masked action has probability 0) ----

def masked_log_probs(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """log pi over the last axis with masked entries at -inf (exactly zero probability)."""
    return torch.log_softmax(logits.masked_fill(~mask, NEG_INF), dim=-1)


def masked_entropy(logp: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    # Masked entries: p = 0 and logp = -inf. Zero logp *before* multiplying, or the
    # backward pass computes 0 * inf = nan even though the forward value is masked out.
    safe = torch.where(mask, logp, torch.zeros_like(logp))
    return -(safe.exp() * safe * mask).sum(-1)


def sample_masked(logits: np.ndarray, mask: np.ndarray, rng: np.random.Generator,
                  greedy: bool = False) -> np.ndarray:
    """Sample rows of a masked categorical by Gumbel-max (numpy: acting batches are tiny).

    Masked entries score -inf, so they can never win the argmax, however large
    their logits. ``greedy`` takes the argmax of the masked logits instead.
    """
    scores = logits.astype(np.float64)
    if not greedy:
        scores = scores + rng.gumbel(size=scores.shape)
    scores[~mask] = -np.inf
    return scores.argmax(-1)
