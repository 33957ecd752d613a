"""A trained checkpoint as a ``Policy``: acts through the same interface as the heuristics.

    policy = load_policy("runs/hseac/checkpoints/latest.pt")
    policy.reset(env, seed=0)
    actions = policy.act(batch.obs, batch.mask)

``act_batch(batch)`` (what ``warehouse.envs.api.policy_actions`` calls) evaluates
only the deciding agents, as training does; plain ``act(obs, mask)`` takes the
deciding flags of the last step of the env given to ``reset`` (``env.last_deciding``)
when ``mask`` is that step's (``env.last_mask``), so both play the same episode, the
one ``warehouse eval`` plays. (Treating every agent as deciding drew the random
stream and set the manager's goals for busy agents too: a different episode, greedy
ones included.) The test is equality: another env's mask, or an env without those
read-outs, makes every agent with a valid action besides the no-op choose, but an
older step's mask equal to the last one's is taken as the last one's; pass
``deciding`` (or use ``act_batch``) when acting on other steps than the env's last.
Hierarchical policies read ``env.manager_obs()`` from the env given to ``reset``.
Actions are sampled from the policy, as during
training (pick rates comparable with the training curves); ``greedy=True``
takes the most probable action instead. One exception keeps greedy play from
stalling: when every choosing agent waits (the no-op) and the observations are
those of the previous such step, the wait changed nothing and, being
deterministic, would repeat until the env's time cap (a PTG env passes 5 s per
such step); that step is retaken with the no-op removed from the choosing
agents' masks.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from warehouse.errors import WarehouseError
from warehouse.learn.checkpoint import load_checkpoint
from warehouse.learn.config import TrainConfig
from warehouse.learn.lookahead import LookaheadFeatures
from warehouse.learn.model import EnvSpec, Learner


def _from_last_step(env: Any, mask: dict[str, np.ndarray], kinds: tuple[str, ...]) -> bool:
    """Whether ``mask`` is the env's last step's, so that its deciding flags belong to it."""
    last = getattr(env, "last_mask", None)
    if last is None or getattr(env, "last_deciding", None) is None:
        return False
    return all(np.array_equal(np.asarray(mask[k]), last[k]) for k in kinds)


class TrainedPolicy:
    def __init__(self, model: Learner, config: TrainConfig, *, greedy: bool = False, source: str = ""):
        self.model = model.eval()
        self.config = config
        self.greedy = greedy
        self.source = source
        self.rng = np.random.default_rng(0)
        self.env: Any = None
        self._waited_on: dict[str, np.ndarray] | None = None   # observations of the last all-wait greedy step
        self._lookahead: LookaheadFeatures | None = None       # the planner of a model with lookahead features

    @property
    def name(self) -> str:
        return self.config.algo

    def reset(self, env: Any, seed: int | None = None) -> None:
        spec = EnvSpec.of(env)
        if not spec.same_env_for(self.model.spec, distances=self.model.distances is not None,
                                 coordination=self.model.coordination is not None):
            raise WarehouseError(f"{self.source or 'policy'}: trained on a different env, {self.config.layout} "
                                 f"(agents {self.model.spec.n_agents}, obs {self.model.spec.obs_dim}, "
                                 f"actions {self.model.spec.n_actions}); got agents {spec.n_agents}, "
                                 f"obs {spec.obs_dim}, actions {spec.n_actions}")
        self.env = env
        self.rng = np.random.default_rng(0 if seed is None else int(seed))
        self._waited_on = None
        if self.config.lookahead:   # the planner whose gains the actors read, on this env, as in training
            self._lookahead = LookaheadFeatures(self.config.lookahead, 1, self.config.lookahead_base_z)
            self._lookahead.reset(0, env, seed)

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray],
            deciding: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before act()")
        kinds = self.model.spec.kinds
        m = {k: (np.asarray(mask[k]) != 0)[None] for k in kinds}
        o = {k: np.asarray(obs[k], np.float32)[None] for k in kinds}
        if deciding is None and _from_last_step(self.env, mask, kinds):
            deciding = self.env.last_deciding
        if deciding is None:
            deciding = {k: np.ones(m[k].shape[:2], bool) for k in kinds}
        else:
            deciding = {k: np.asarray(deciding[k], bool)[None] for k in kinds}
        gains = None if self._lookahead is None else self._lookahead.batch([0], o, m)
        with torch.no_grad():
            step = self.model.act(o, m, deciding, lambda e: self.env.manager_obs(), self.rng,
                                  greedy=self.greedy, lookahead=gains)
            if self.greedy and everyone_waits(step.actions, step.choosers):
                if self._waited_on is not None and all(np.array_equal(o[k], self._waited_on[k]) for k in kinds):
                    moving = {k: m[k].copy() for k in kinds}
                    for k in kinds:
                        moving[k][..., 0] &= ~step.choosers[k]
                    step = self.model.act(o, moving, deciding, lambda e: self.env.manager_obs(), self.rng,
                                          greedy=True, lookahead=gains)
                    self._waited_on = None
                else:
                    self._waited_on = {k: o[k].copy() for k in kinds}
            else:
                self._waited_on = None
        return {k: step.actions[k][0] for k in kinds}

    def act_batch(self, batch: Any) -> dict[str, np.ndarray]:
        """Actions for a StepBatch: only its deciding agents are evaluated."""
        return self.act(batch.obs, batch.mask, batch.deciding)


def everyone_waits(actions: dict[str, np.ndarray], choosers: dict[str, np.ndarray]) -> bool:
    """True when some agent chooses and every choosing agent took the no-op (action 0)."""
    chose = np.concatenate([actions[k][choosers[k]] for k in choosers])
    return chose.size > 0 and not chose.any()


def load_policy(path: str | Path, *, greedy: bool = False, threads: int | None = None) -> TrainedPolicy:
    """Rebuild the networks stored in a checkpoint (WarehouseError if it is not one)."""
    ckpt = load_checkpoint(path)
    try:
        cfg = TrainConfig.from_dict(dict(ckpt["config"]))
        spec = EnvSpec.from_dict(ckpt["env_spec"])
        model = Learner(cfg, spec)
        model.load_state_dict(ckpt["model"])
    except WarehouseError:
        raise
    except Exception as exc:
        raise WarehouseError(f"{path}: checkpoint does not match this version's networks ({exc})") from None
    if threads is not None:
        torch.set_num_threads(threads)
    return TrainedPolicy(model, cfg, greedy=greedy, source=str(path))
