"""Macro-action transitions of one agent kind across K lockstep envs.

An agent's transition opens when it makes a choice (it is deciding and has a
valid action besides the no-op) and closes at its next choice, or at the end of
the episode. In between, its rewards are accumulated with the discount of the
step they arrive in: ``R = sum_j gamma^j r_{t+j}`` and the transition's
discount is ``gamma^k`` for a k-step macro action (0 when the episode ended).
Busy steps and forced no-ops (only the no-op valid) are never trained on; their
rewards belong to the open macro action. Closed transitions wait in the
buffer for the next update; open ones carry over to the next rollout. A
transition closed at its episode's end (terminal, or cut by the cap) is marked
``ends``: its agent's chain of decisions in that episode stops there.
"""

from __future__ import annotations

import numpy as np


class KindBuffer:
    def __init__(self, n_envs: int, n_agents: int, obs_dim: int, n_actions: int):
        self.n_envs, self.n_agents = n_envs, n_agents
        shape = (n_envs, n_agents)
        self.open = np.zeros(shape, bool)
        self.obs = np.zeros((*shape, obs_dim), np.float32)
        self.mask = np.zeros((*shape, n_actions), bool)
        self.act = np.zeros(shape, np.int64)
        self.ret = np.zeros(shape, np.float64)
        self.disc = np.ones(shape, np.float64)
        self.seq = np.zeros(shape, np.int64)        # decisions so far, per agent (links chains)
        self.mgr = np.full(shape, -1, np.int64)      # manager record that gave the goal
        self._closed: list[dict[str, np.ndarray]] = []

    def accumulate(self, reward: np.ndarray, gamma: float, env_active: np.ndarray) -> None:
        """Add one step of rewards [K, n] to every open macro action of an active env."""
        m = self.open & env_active[:, None]
        self.ret[m] += self.disc[m] * reward[m]
        self.disc[m] *= gamma

    def close(self, select: np.ndarray, next_obs: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Close the open transitions in ``select`` [K, n]; next_obs [K, n, d], None = episode ended.

        Returns (manager record ids, rewards) of the closed transitions, for eq. 1.
        """
        e, i = np.nonzero(select)
        return self.close_rows(e, i, None if next_obs is None else next_obs[e, i])

    def close_rows(self, e: np.ndarray, i: np.ndarray, next_obs: np.ndarray | None,
                   ends_chain: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Close the open transitions of agents (e[j], i[j]); next_obs[j] their observation now (None = the
        episode ended: terminal). ``ends_chain``: no later decision of these agents links to these."""
        is_open = self.open[e, i]
        e, i = e[is_open], i[is_open]
        if e.size == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        terminal = next_obs is None
        chunk = {
            "obs": self.obs[e, i],
            "mask": self.mask[e, i],
            "act": self.act[e, i],
            "reward": self.ret[e, i],
            "discount": np.zeros(e.size) if terminal else self.disc[e, i],
            "next_obs": np.zeros_like(self.obs[e, i]) if terminal else next_obs[is_open],
            "agent": i.astype(np.int64),
            "stream": (e * self.n_agents + i).astype(np.int64),
            "seq": self.seq[e, i],
            "ends": np.full(e.size, terminal or ends_chain),
        }
        self._closed.append(chunk)
        self.open[e, i] = False
        return self.mgr[e, i], chunk["reward"]

    def open_new(self, select: np.ndarray, obs: np.ndarray, mask: np.ndarray, act: np.ndarray,
                 mgr: np.ndarray | None = None) -> None:
        e, i = np.nonzero(select)
        self.open_rows(e, i, obs[e, i], mask[e, i], act[e, i], None if mgr is None else mgr[e, i])

    def open_rows(self, e: np.ndarray, i: np.ndarray, obs: np.ndarray, mask: np.ndarray, act: np.ndarray,
                  mgr: np.ndarray | None = None) -> None:
        """Open a macro action for agents (e[j], i[j]) with row j of obs / mask / act."""
        self.open[e, i] = True
        self.obs[e, i] = obs
        self.mask[e, i] = mask
        self.act[e, i] = act
        self.ret[e, i] = 0.0
        self.disc[e, i] = 1.0
        self.seq[e, i] += 1
        self.mgr[e, i] = -1 if mgr is None else mgr

    def close_at_cut(self, env: int, next_rows) -> tuple[np.ndarray, np.ndarray]:
        """The episode of ``env`` was cut by its cap: close its open transitions on ``next_rows(agents)`` (the
        rows their values are read from, [len(agents), d]), not as terminal, and end their chains there: the
        next episode's first transitions are not linked to these (their discount no longer stops the GAE sum)."""
        i = np.flatnonzero(self.open[env])
        out = self.close_rows(np.full(i.size, env), i, next_rows(i), ends_chain=True)
        self.seq[env, i] += 1
        return out

    def close_env(self, env: int) -> tuple[np.ndarray, np.ndarray]:
        """The episode of ``env`` ended: close its open transitions as terminal."""
        i = np.flatnonzero(self.open[env])
        return self.close_rows(np.full(i.size, env), i, None)

    def __len__(self) -> int:
        return sum(len(c["act"]) for c in self._closed)

    def take(self) -> dict[str, np.ndarray] | None:
        """All closed transitions, oldest first, and empty the buffer."""
        if not self._closed:
            return None
        out = {k: np.concatenate([c[k] for c in self._closed]) for k in self._closed[0]}
        self._closed = []
        return out
