"""All networks of one learner and its batched acting step (shared by training and evaluation).

``EnvSpec`` is what the networks need to know about an env (dims, zones); it is
saved in checkpoints so that a policy can be rebuilt without the env.
``Learner.act`` chooses actions for every choosing agent of K envs at once:
one manager call for all envs (hierarchical), one stacked worker call per kind.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import torch
from torch import nn

from warehouse.envs.distances import ActionDistances
from warehouse.envs.ptg.coordination import Coordination
from warehouse.errors import WarehouseError
from warehouse.learn.config import TrainConfig
from warehouse.learn.manager import (ZoneIndex, one_hot, restrict_to_zone, zone_best, zone_distances, zone_mask,
                                     zone_slots)
from warehouse.learn.networks import ManagerNet, RowGroups, RunningNorm, WorkerNets, sample_masked


@dataclass
class EnvSpec:
    kinds: tuple[str, ...]
    n_agents: dict[str, int]
    obs_dim: dict[str, int]
    n_actions: dict[str, int]
    n_zones: int
    manager_obs_dim: int
    action_zone: dict[str, list[int]]
    # How to read an agent's position from its observation (ActionDistances.meta()), for envs that have
    # action_distances(); the table itself comes from the env (training) or the model's state dict (a checkpoint).
    distances: dict[str, Any] | None = None
    distance_table: np.ndarray | None = field(default=None, repr=False, compare=False)
    # What the coordination features read from observations (Coordination.meta()), for envs with coordination().
    coordination: dict[str, Any] | None = None

    @classmethod
    def of(cls, env: Any) -> "EnvSpec":
        dist = env.action_distances() if hasattr(env, "action_distances") else None
        coordination = env.coordination().meta() if hasattr(env, "coordination") else None
        return cls(kinds=tuple(env.kinds), n_agents={k: int(env.n_agents[k]) for k in env.kinds},
                   obs_dim={k: int(env.obs_dim[k]) for k in env.kinds},
                   n_actions={k: int(env.n_actions[k]) for k in env.kinds}, n_zones=int(env.n_zones),
                   manager_obs_dim=int(env.manager_obs_dim),
                   action_zone={k: [int(z) for z in np.asarray(env.action_zone[k])] for k in env.kinds},
                   distances=None if dist is None else dist.meta(),
                   distance_table=None if dist is None else dist.table, coordination=coordination)

    def to_dict(self) -> dict[str, Any]:
        return {"kinds": list(self.kinds), "n_agents": dict(self.n_agents), "obs_dim": dict(self.obs_dim),
                "n_actions": dict(self.n_actions), "n_zones": self.n_zones,
                "manager_obs_dim": self.manager_obs_dim, "action_zone": {k: list(v) for k, v in self.action_zone.items()},
                "distances": self.distances, "coordination": self.coordination}

    def same_env_for(self, other: "EnvSpec", *, distances: bool, coordination: bool) -> bool:
        """Whether a model built on ``other`` fits this env: the read-outs a model does not use (distance
        features off, coordination features off) are left out, so a checkpoint from before the env
        offered them still resumes and plays."""
        def used(spec: "EnvSpec") -> "EnvSpec":
            return dataclasses.replace(spec, distances=spec.distances if distances else None,
                                       coordination=spec.coordination if coordination else None)
        return used(self) == used(other)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EnvSpec":
        return cls(kinds=tuple(d["kinds"]), n_agents=dict(d["n_agents"]), obs_dim=dict(d["obs_dim"]),
                   n_actions=dict(d["n_actions"]), n_zones=int(d["n_zones"]),
                   manager_obs_dim=int(d["manager_obs_dim"]), action_zone=dict(d["action_zone"]),
                   distances=d.get("distances"),   # checkpoints before distance features have none
                   coordination=d.get("coordination"))


def choosing_agents(deciding: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The agents that choose this step, per kind [K, n]: deciding, with a valid action besides the no-op."""
    return {k: deciding[k] & mask[k][:, :, 1:].any(-1) for k in deciding}


@dataclass
class ActStep:
    """One lockstep step's choices: what the trainer stores.

    ``actions`` / ``choosers`` / ``zones`` are [K, n_kind]; the choosing agents are
    ``rows[kind] = (env index, agent index)`` and their worker observations (with the
    goal one-hot in the hierarchical variants), masks and actions are row arrays.
    """

    actions: dict[str, np.ndarray]
    choosers: dict[str, np.ndarray]
    rows: dict[str, tuple[np.ndarray, np.ndarray]]
    obs_rows: dict[str, np.ndarray]
    mask_rows: dict[str, np.ndarray]
    zones: dict[str, np.ndarray] = field(default_factory=dict)
    # hierarchical: per env that got a manager decision: (env, manager obs, zones [W], zone mask [W, Z])
    decisions: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    # zone distance features: each choosing row's distance to the nearest valid location per zone [N, Z]
    zone_dist: dict[str, np.ndarray] = field(default_factory=dict)


class Learner(nn.Module):
    def __init__(self, cfg: TrainConfig, spec: EnvSpec):
        super().__init__()
        self.spec = spec
        self.hierarchical = cfg.hierarchical
        self.goal_noop = cfg.goal_noop
        self.worker_noop = cfg.worker_noop
        self.n_choices = spec.n_zones + 1
        extra = self.n_choices if self.hierarchical else 0
        # Distance features of the workers' actors (worker_distances) and of the manager's zone heads
        # (zone_distances) read agents' positions through one ActionDistances.
        self.worker_distances = cfg.distance_features
        self.zone_distances = self.hierarchical and cfg.zone_distance_features
        self.distances = self._distances(spec) if self.worker_distances or self.zone_distances else None
        table_shape = tuple(self.distances.table.shape) if self.worker_distances else None
        if cfg.coordination_features and spec.coordination is None:
            raise WarehouseError("coordination_features needs an env with coordination() (the PTG env has it; "
                                 "GTP has none): leave it off")
        self.zone_coordination = self.zone_distances and cfg.zone_coordination_features
        # Lookahead features: per-location gains of a planner's tries (warehouse.learn.lookahead), given to act().
        self.lookahead = bool(cfg.lookahead)
        self.zone_lookahead = self.zone_distances and self.lookahead
        channels = int(cfg.coordination_features) + int(self.lookahead)   # per-action blocks in a worker row
        # Zone slots (h*): the actors' outputs are places within a zone, derived from the spec's action zones.
        slots = ({k: zone_slots(np.asarray(spec.action_zone[k]))[0] for k in spec.kinds}
                 if self.hierarchical and cfg.zone_slot_actor else dict.fromkeys(spec.kinds))
        self.workers = nn.ModuleDict({
            k: WorkerNets(1 if cfg.sharing == "shared" else spec.n_agents[k], spec.obs_dim[k] + extra,
                          spec.n_actions[k], cfg.worker_hidden, distance_table_shape=table_shape,
                          channels=channels, slot_of_action=slots[k])
            for k in spec.kinds})
        if self.worker_distances:
            for k in spec.kinds:
                self.workers[k].actor.set_table(self.distances.table)
        self.coordination = self._coordination(spec) if cfg.coordination_features else None
        worker_obs = ({k: (spec.n_agents[k], spec.obs_dim[k]) for k in spec.kinds}
                      if cfg.manager_head_obs else None)
        self.manager = (ManagerNet(spec.manager_obs_dim, sum(spec.n_agents.values()), self.n_choices,
                                   cfg.manager_hidden, per_worker_values=cfg.manager_credit == "worker",
                                   worker_obs=worker_obs, zone_distances=self.zone_distances,
                                   zone_channels=1 + int(self.zone_coordination) + int(self.zone_lookahead))
                        if self.hierarchical else None)
        if cfg.distance_prior:
            self._start_linear_gates(0, 0, -float(cfg.distance_prior), zone_heads=self.zone_distances)
        if cfg.coordination_prior:
            self._start_linear_gates(1, 1, -float(cfg.coordination_prior), zone_heads=self.zone_coordination)
        if cfg.lookahead_prior:   # after the coordination gates where those are on: a gain is good, so +prior
            self._start_linear_gates(1 + int(cfg.coordination_features), 1 + int(self.zone_coordination),
                                     float(cfg.lookahead_prior), zone_heads=self.zone_lookahead)
        if self.zone_distances:   # the zone heads' own copy of the table, so a checkpoint carries it
            self.register_buffer("zone_distance_table", torch.from_numpy(np.array(self.distances.table, np.float32)))
        self.obs_norm = nn.ModuleDict({k: RunningNorm(spec.obs_dim[k], cfg.obs_norm) for k in spec.kinds})
        self.manager_norm = RunningNorm(spec.manager_obs_dim, cfg.obs_norm) if self.hierarchical else None
        self.action_zone = {k: np.asarray(spec.action_zone[k], np.int64) for k in spec.kinds}
        self.zones = {k: ZoneIndex(self.action_zone[k], self.n_choices) for k in spec.kinds}

    @torch.no_grad()
    def _start_linear_gates(self, channel: int, zone_channel: int, value: float, zone_heads: bool) -> None:
        """Bias of the linear gate (d, not sqrt(d) or d^2) of the actors' gate set ``channel`` (0: the distance,
        then the per-action channels: coordination, lookahead, those that are on) = value, in every actor
        and, with ``zone_heads``, of gate set ``zone_channel`` (the same order) in every zone head."""
        for k in self.spec.kinds:
            actor = self.workers[k].actor
            actor.head.biases[-1][..., actor.n_logits + channel * actor.BASIS] = value
            if zone_heads:
                self.manager.kind_heads[k].biases[-1][..., self.n_choices + zone_channel * self.manager.BASIS] = value

    @staticmethod
    def _distances(spec: EnvSpec) -> ActionDistances:
        if spec.distances is None:
            raise WarehouseError("distance_features and zone_distance_features need an env with action_distances() "
                                 "(the GTP and PTG envs have it); this env has none: leave them off")
        meta = spec.distances
        table = (spec.distance_table if spec.distance_table is not None
                 else np.zeros(meta["table_shape"], np.float32))   # a checkpoint's state dict fills it
        if any(table.shape[1] != spec.n_actions[k] for k in spec.kinds):
            raise WarehouseError("distance table and action counts disagree")
        return ActionDistances(table, np.asarray(meta["position_of"], np.int64),
                               {k: tuple(v) for k, v in meta["fields"].items()})

    def _coordination(self, spec: EnvSpec) -> Coordination:
        # Its distances are a view of the actors' basis (d, the first of its three terms): set from the env
        # above, or loaded in place from a checkpoint's state dict, where self.distances.table stays zeros.
        table = self.workers[spec.kinds[0]].actor.basis.numpy()[..., 0]
        return Coordination.from_meta(spec.coordination, dataclasses.replace(self.distances, table=table))

    def worker_row_dim(self, kind: str) -> int:
        """Width of a stored worker row: observation, goal one-hot (h*), coordination quantities per action
        (coordination features), lookahead gains per action (lookahead), position id (distance features)."""
        return (self.spec.obs_dim[kind] + (self.n_choices if self.hierarchical else 0)
                + (self.spec.n_actions[kind] if self.coordination is not None else 0)
                + (self.spec.n_actions[kind] if self.lookahead else 0)
                + (1 if self.worker_distances else 0))

    def cut_rows(self, kind: str, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The worker rows a time-limit bootstrap values at an episode's cut: the open transitions' stored rows
        [N, row_dim] with the env's part replaced by the last observations ``obs`` [N, obs_dim] and what is read
        from it (coordination channel, position id) read again; an h* row keeps its open goal's one-hot (a busy
        worker is valued as going on with it). No lookahead: its gains need the planner's tries."""
        if self.lookahead:
            raise WarehouseError("time_limit_bootstrap reads no lookahead gains at the cut: leave --lookahead off")
        d = self.spec.obs_dim[kind]
        out = np.array(rows, np.float32)
        out[:, :d] = obs
        if self.worker_distances:   # the tail as act() builds it: [coordination channel], position id
            if self.coordination is not None:
                start = d + (self.n_choices if self.hierarchical else 0)
                out[:, start:start + self.spec.n_actions[kind]] = self.coordination.channel(kind, obs)
            out[:, -1] = self.distances.positions(kind, obs)
        return out

    # ---- observation normalisation (raw observations are stored; networks see normalised ones) ----
    def normalise_worker(self, kind: str, x: np.ndarray) -> np.ndarray:
        """x [..., obs_dim (+ zone one-hot)]: normalise the env's part, keep the goal one-hot."""
        d = self.spec.obs_dim[kind]
        head = self.obs_norm[kind](x[..., :d])
        if x.shape[-1] == d:
            return np.ascontiguousarray(head, dtype=np.float32)
        return np.concatenate([head, x[..., d:]], -1).astype(np.float32)

    def normalise_manager(self, x: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(self.manager_norm(x), dtype=np.float32)

    def update_normalisers(self, seen: dict[str, np.ndarray]) -> None:
        """After a gradient step: fold in the raw observations of the transitions just trained on."""
        for k, x in seen.items():
            if k == "__manager__":
                self.manager_norm.update(x)
            else:
                self.obs_norm[k].update(x[:, :self.spec.obs_dim[k]])

    # ---- network calls ---------------------------------------------------
    def own_values(self, kind: str, x: torch.Tensor, agent: torch.Tensor) -> torch.Tensor:
        """V of each transition under its own agent's critic: x [N, d] -> [N]."""
        nets = self.workers[kind]
        if nets.members == 1:
            return nets.value(x.unsqueeze(0))[0]
        return RowGroups(agent, nets.members).run(nets.critic, x).squeeze(-1)

    # ---- acting ------------------------------------------------------------
    @torch.inference_mode()
    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray], deciding: dict[str, np.ndarray],
            manager_obs: Callable[[int], np.ndarray], rng: np.random.Generator, greedy: bool = False,
            forced: dict[str, np.ndarray] | None = None, lookahead: dict[str, np.ndarray] | None = None) -> ActStep:
        """obs [K, n, d], mask bool [K, n, A], deciding bool [K, n]; manager_obs(env) -> [m_dim].

        ``lookahead`` (with lookahead features): per kind [K, n, A] float32, the planner's gains per location
        as the actors read them (``warehouse.learn.lookahead``); they ride in the stored rows, so updates
        replay them.

        ``forced`` (an expert's actions per kind, [K, n] env action ids): where one is a location the
        choosing worker may take, it replaces the sampled action, and its zone the manager's sampled
        goal; elsewhere (an expert's no-op, a location the worker's mask refuses) the sample stands.

        Only agents that choose are sampled; networks run on the envs holding one
        (one stacked call per kind), so busy agents cost nothing. Each kind's choosing
        rows are normalised and grouped by agent once, for the worker-aware manager
        heads and the workers' actors alike.
        """
        kinds = self.spec.kinds
        choosers = choosing_agents(deciding, mask)
        step = ActStep(actions={}, choosers=choosers, rows={}, obs_rows={}, mask_rows={})
        if self.lookahead and lookahead is None:
            raise ValueError("this model reads lookahead features: pass act(..., lookahead=...)")
        normed, groups, coord, gains = {}, {}, {}, {}
        aware = self.hierarchical and self.manager.worker_aware
        for k in kinds:
            e, i = np.nonzero(choosers[k])
            step.rows[k] = (e, i)
            normed[k] = self.normalise_worker(k, obs[k][e, i])
            if self.coordination is not None:   # per-action facts about the other kind: actors and zone heads
                coord[k] = self.coordination.channel(k, obs[k][e, i])
            if self.lookahead:
                gains[k] = np.asarray(lookahead[k], np.float32)[e, i]
            if aware or self.workers[k].actor.members > 1:   # only per-agent networks need rows grouped by agent
                groups[k] = RowGroups(i, self.spec.n_agents[k])
        if self.hierarchical:
            self._assign_zones(step, obs, mask, normed, groups, coord, gains, manager_obs, rng, greedy, forced)
        for k in kinds:
            e, i = step.rows[k]
            o, m, x = obs[k][e, i], mask[k][e, i], normed[k]
            if self.hierarchical:
                z = step.zones[k][e, i]
                goal = one_hot(z, self.n_choices)
                o, x = np.concatenate([o, goal], -1), np.concatenate([x, goal], -1)
                m = restrict_to_zone(m, self.action_zone[k], z, keep_noop=self.goal_noop)
            elif not self.worker_noop:   # a choosing agent has a valid location, so its row keeps one
                m = m.copy()
                m[:, 0] = False
            if self.worker_distances:   # the position rides at the end of the row, raw
                raw = o[:, :self.spec.obs_dim[k]]
                tail = [self.distances.positions(k, raw).astype(np.float32)[:, None]]
                if self.lookahead:
                    tail.insert(0, gains[k])
                if self.coordination is not None:
                    tail.insert(0, coord[k])
                o, x = np.concatenate([o, *tail], -1), np.concatenate([x, *tail], -1)
            step.obs_rows[k], step.mask_rows[k] = o, m
            actions = np.zeros(choosers[k].shape, np.int64)
            if e.size:
                net = self.workers[k].actor
                if net.members == 1:   # shared network: one call on the choosing rows
                    logits = net(torch.from_numpy(x).unsqueeze(0))[0].numpy()
                else:                  # a network per agent: rows grouped by agent, one stacked call
                    logits = groups[k].run(net, x)
                actions[e, i] = sample_masked(logits, m, rng, greedy)
                if forced is not None:
                    f = forced[k][e, i]
                    take = (f > 0) & m[np.arange(len(f)), f]
                    actions[e[take], i[take]] = f[take]
            step.actions[k] = actions
        return step

    def zone_distance_rows(self, kind: str, obs: np.ndarray, mask: np.ndarray,
                           coord: np.ndarray | None = None, gains: np.ndarray | None = None) -> np.ndarray:
        """Raw worker observations [N, obs_dim] and env masks [N, A] -> distance to each zone's nearest
        valid location [N, Z] (the zone heads' extra input). With zone coordination (``coord`` = the rows'
        coordination channel [N, A]) also, per zone, the best (own distance + coordination) / 2 over its
        valid locations; with lookahead (``gains`` = the rows' lookahead channel [N, A]) also the best
        gain over its valid locations (0 where none was tried): [N, (1 + channels) Z]."""
        table = self.zone_distance_table.numpy()
        d = table[self.distances.positions(kind, obs)]
        parts = [zone_distances(d, mask, self.zones[kind])]
        if self.zone_coordination:
            parts.append(zone_distances(0.5 * (d + coord), mask, self.zones[kind]))
        if self.zone_lookahead:
            parts.append(zone_best(gains, mask, self.zones[kind]))
        return parts[0] if len(parts) == 1 else np.concatenate(parts, -1)

    def _assign_zones(self, step: ActStep, obs, mask, normed, groups, coord, gains, manager_obs, rng, greedy,
                      forced: dict[str, np.ndarray] | None = None) -> None:
        kinds = self.spec.kinds
        chooser_all = np.concatenate([step.choosers[k] for k in kinds], 1)          # [K, W]
        envs = np.flatnonzero(chooser_all.any(1))
        for k in kinds:
            step.zones[k] = np.full(step.choosers[k].shape, -1, np.int64)
        if envs.size == 0:
            return
        zmask = np.concatenate([zone_mask(mask[k][envs], self.zones[k]) for k in kinds], 1)  # [E, W, Z]
        chosen = chooser_all[envs]
        zmask &= chosen[..., None]
        mobs = np.stack([np.asarray(manager_obs(int(e)), np.float32) for e in envs])
        mobs_n = torch.from_numpy(self.normalise_manager(mobs))
        z = np.full(chosen.shape, -1, np.int64)
        if not self.manager.worker_aware:
            logits, _ = self.manager(mobs_n)
            j, w = np.nonzero(chosen)
            z[j, w] = sample_masked(logits.numpy()[j, w], zmask[j, w], rng, greedy)
        else:   # each kind's heads on (trunk features of the env, the worker's own observation)
            feats = self.manager.trunk(mobs_n).numpy()
            offset = 0
            for k in kinds:
                e, i = step.rows[k]
                if e.size:
                    j = np.searchsorted(envs, e)   # the row's env among those the manager decides for
                    x = np.concatenate([feats[j], normed[k]], -1)
                    zd = None
                    if self.zone_distances:
                        zd = self.zone_distance_rows(k, obs[k][e, i], mask[k][e, i], coord.get(k), gains.get(k))
                        step.zone_dist[k] = zd
                        x = np.concatenate([x, zd], -1)
                    logits = self.manager.zone_logits(groups[k].run(self.manager.kind_heads[k], x), zd)
                    z[j, offset + i] = sample_masked(logits, zmask[j, offset + i], rng, greedy)
                offset += self.spec.n_agents[k]
        offset = 0
        for k in kinds:
            n = self.spec.n_agents[k]
            if forced is not None:   # the expert's location sets the goal: its zone (valid, as the location is)
                zf = z[:, offset:offset + n]
                f = forced[k][envs]
                fz = self.action_zone[k][f]
                allowed = np.take_along_axis(mask[k][envs], f[..., None], -1)[..., 0]
                take = (zf >= 0) & (f > 0) & (fz >= 0) & allowed
                zf[take] = fz[take]
            step.zones[k][envs] = z[:, offset:offset + n]
            offset += n
        step.decisions = [(int(e), mobs[r], z[r], zmask[r]) for r, e in enumerate(envs)]
