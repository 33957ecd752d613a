"""PettingZoo ``ParallelEnv`` face over any ArrayEnv (GTP, PTG, ...).

| | |
|---|---|
| agents | ``{kind}_{i}`` for each kind in ``env.kinds`` (``agv_0..``, ``picker_0..``); they never leave mid-episode |
| observation space | ``Dict(observation=Box(-inf, inf, (obs_dim[kind],), float32), action_mask=Box(0, 1, (n_actions[kind],), int8))`` |
| action space | ``Discrete(n_actions[kind])``; 0 = no-op, always legal |
| rewards | the array env's per-agent rewards of the step |
| termination / truncation | all agents end together: a PTG episode whose last order is picked terminates; one stopped by its time or step cap, and every (fixed-length) GTP episode, truncates |
| info | per agent: ``deciding`` (idle, will take a new target) plus the step's counters; at the end also ``episode`` stats and ``pick_rate`` |
| state() | the array env's global state vector |

Actions left out of the dict default to the no-op. Unknown agent names or
out-of-range actions raise ValueError. A masked-out action (``action_mask`` 0) is
the array env's to judge: GTP makes it a no-op (``enforce_mask=True``); PTG
refuses it unless made with ``masked_actions="noop"`` (what PettingZoo's
``parallel_seed_test``, which samples without the mask, needs). ``reset(options=...)`` passes the keys
the array env's reset takes (PTG: ``orders`` for scripted orders) and ignores others.
"""

from __future__ import annotations

import inspect
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from warehouse.envs.api import RENDER_MODES, checked_render_mode, episode_truncated


class ArrayParallelEnv(ParallelEnv):
    metadata: ClassVar[dict[str, Any]] = {"name": "warehouse", "render_modes": list(RENDER_MODES), "is_parallelizable": True}

    def __init__(self, env, *, render_mode: str | None = None, name: str | None = None):
        checked_render_mode(render_mode)
        if not getattr(env, "observing", True):
            raise ValueError("the PettingZoo face needs an env that builds observations; this one was made with "
                             "observing=False (a planner's copy: PTGEnv.clone(observing=False))")
        self.env = env
        self.render_mode = render_mode
        if name:
            self.metadata = dict(self.metadata, name=name)
        self._slots: list[tuple[str, str, int]] = [
            (f"{kind}_{i}", kind, i) for kind in env.kinds for i in range(env.n_agents[kind])
        ]
        self.possible_agents = [a for a, _, _ in self._slots]
        self._kind_of = {a: (k, i) for a, k, i in self._slots}
        self.agents: list[str] = []
        self._obs_spaces = {
            kind: spaces.Dict({
                "observation": spaces.Box(-np.inf, np.inf, (env.obs_dim[kind],), np.float32),
                "action_mask": spaces.Box(0, 1, (env.n_actions[kind],), np.int8),
            })
            for kind in env.kinds
        }
        self._act_spaces = {kind: spaces.Discrete(env.n_actions[kind]) for kind in env.kinds}
        state_dim = int(getattr(env, "state_dim", 0)) or None
        if state_dim:
            self.state_space = spaces.Box(-np.inf, np.inf, (state_dim,), np.float32)
        self._batch = None

    def observation_space(self, agent: str) -> spaces.Space:  # one shared object per kind
        return self._obs_spaces[self._kind(agent)[0]]

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_spaces[self._kind(agent)[0]]

    def _kind(self, agent: str) -> tuple[str, int]:
        try:
            return self._kind_of[agent]
        except KeyError:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents[0]}..") from None

    def reset(self, seed: int | None = None, options: dict | None = None):
        # the options the array env's reset takes reach it (PTG: orders=(locations, units)); others are ignored,
        # as PettingZoo's API test expects of any env
        takes = inspect.signature(self.env.reset).parameters
        batch = self.env.reset(seed=seed, **{k: v for k, v in (options or {}).items() if k in takes and k != "seed"})
        self.agents = list(self.possible_agents)
        self._batch = batch
        return self._obs(batch), self._infos(batch)

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("no episode running (not reset yet, or the last one ended); call reset()")
        arrays = {kind: np.zeros(self.env.n_agents[kind], dtype=np.int64) for kind in self.env.kinds}
        for agent, a in actions.items():
            kind, i = self._kind(agent)
            arrays[kind][i] = _action_index(agent, a)
        batch = self.env.step(arrays)
        self._batch = batch
        obs, infos = self._obs(batch), self._infos(batch)
        rewards = {a: float(batch.reward[k][i]) for a, k, i in self._slots}
        cut = episode_truncated(batch)   # warehouse.learn's trainer bootstraps there only when asked: docs/learners.md
        terminations = dict.fromkeys(self.possible_agents, bool(batch.done) and not cut)
        truncations = dict.fromkeys(self.possible_agents, cut)
        if batch.done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _obs(self, batch) -> dict[str, dict[str, np.ndarray]]:
        return {a: {"observation": batch.obs[k][i], "action_mask": batch.mask[k][i]} for a, k, i in self._slots}

    def _infos(self, batch) -> dict[str, dict]:
        common = {k: v for k, v in batch.info.items() if k != "episode"}
        if "episode" in batch.info:
            common["episode"] = batch.info["episode"]
            common["pick_rate"] = batch.info["episode"].get("pick_rate")
        return {a: {"deciding": bool(batch.deciding[k][i]), **common} for a, k, i in self._slots}

    def state(self) -> np.ndarray:
        return self.env.state()

    def render(self):
        if self.render_mode is None:
            return None
        return self.env.render(self.render_mode)

    def close(self) -> None:
        pass


def _action_index(agent: str, a: Any) -> int:
    """One agent's action as an int, refusing what ``int()`` would silently truncate or cannot read
    (1.5, "x", None), as the array envs refuse non-integral arrays."""
    value = np.asarray(a)
    if value.size != 1:
        raise ValueError(f"{agent}: action must be a single integer, got shape {value.shape}")
    item = value.reshape(()).item()
    if isinstance(item, bool) or not isinstance(item, (int, float)) or (isinstance(item, float) and not item.is_integer()):
        raise ValueError(f"{agent}: action must be an integer, got {a!r}")
    return int(item)
