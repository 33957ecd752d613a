"""Nearest Location (NL): every deciding agent goes to the nearest location its mask allows.

A greedy baseline with no routing and no grouping: an AGV picks the nearest
remaining line of its order (or, with the order complete, the nearest delivery
location); a free picker walks to the nearest location where an AGV needs it.
Distances are the layout's travel metres from where the agent stands; ties go
to the lower location id, and two pickers deciding in one step never pick the
same location. It shows how much of a heuristic's (or a learner's) pick rate
"go near" alone explains.

Reads the env's state through the ``PTGEnv`` it was reset with.
"""

from __future__ import annotations

import numpy as np


def location_metres(layout) -> np.ndarray:
    """float64 [L, L]: the layout's travel metres between locations (NL's and CN's table; the rollout
    planner's native tries play on this same table, so their choices match CN's to the bit)."""
    di = np.asarray(layout.location_dist_index, dtype=np.int64)
    return np.asarray(layout.dist_m, dtype=np.float64)[di][:, di]


class NearestLocation:
    def __init__(self) -> None:
        self.env = None

    def reset(self, env, seed: int | None = None) -> None:
        if getattr(env, "paradigm", None) != "ptg":
            raise ValueError("NL needs a PTG env (warehouse.envs.ptg.PTGEnv)")
        self.env = env
        self._from = location_metres(env.layout)

    def follow(self, env) -> None:
        """Play ``env``, a copy (``PTGEnv.clone``) of the env this policy was reset with, without a reset:
        the distance table is the layout's, shared by every copy, so the rollout planner need not rebuild
        it for each of its thousands of copies."""
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before follow()")
        if env.layout is not self.env.layout:
            raise ValueError("follow() takes a copy of the env this policy was reset with (the same layout); "
                             "reset() it on another env")
        self.env = env

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before act()")
        cur, V = self.env.sim.cur, self.env.n_agents["agv"]
        return {"agv": self.nearest(np.asarray(mask["agv"]) != 0, cur[:V], unique=False),
                "picker": self.nearest(np.asarray(mask["picker"]) != 0, cur[V:], unique=True)}

    def nearest(self, m: np.ndarray, cur: np.ndarray, unique: bool) -> np.ndarray:
        """Each agent's nearest allowed location (action ids) from where it stands (``cur``);
        ``unique``: agents deciding later skip the locations earlier ones took (pickers)."""
        actions = np.zeros(m.shape[0], dtype=np.int64)
        taken = np.zeros(m.shape[1] - 1, dtype=bool)
        for i in np.flatnonzero(m[:, 1:].any(1)).tolist():   # agents with a move to choose
            valid = m[i, 1:] & ~taken
            if not valid.any():
                continue
            d = np.where(valid, self._from[int(cur[i])], np.inf)
            loc = int(np.argmin(d))           # first minimum: the lower location id
            actions[i] = loc + 1
            if unique:
                taken[loc] = True
        return actions
