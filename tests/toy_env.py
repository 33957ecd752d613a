"""A tiny ArrayEnv for learner tests: GTP-like shelves on a line, two agent kinds.

Locations sit on a line of cells: ``n_delivery`` delivery locations at cell 0,
then item locations at cells 1..n_items; item zones are runs of ``zone_size``
items, delivery locations get zone ``n_zones``. Travel takes
ceil(distance / speed) steps (at least 1), during which the agent is busy.

- AGVs: empty -> may target requested items not targeted by another AGV;
  at the item they wait (busy) until a picker is there, then load. Loaded ->
  may target delivery locations; arriving delivers (+1) and a new item is
  requested.
- Pickers: may target items that an empty AGV targets and no other picker
  targets; a picker at the item of a waiting AGV loads it (+0.1) and is free.
- Waiting gives up after ``max_wait`` steps. Everyone gets -0.001 per step.

Random valid actions often pick the no-op or far items; learning to prefer
short trips and coordinated pickers clearly raises deliveries.
"""

from __future__ import annotations

import numpy as np

from warehouse.envs.api import StepBatch


class ToyEnv:
    kinds = ("agv", "picker")

    def __init__(self, *, n_agv: int = 3, n_picker: int = 2, n_delivery: int = 2, n_items: int = 8,
                 zone_size: int = 2, n_requested: int = 3, episode_steps: int = 60, speed: int = 2,
                 max_wait: int = 6):
        self.n_agents = {"agv": n_agv, "picker": n_picker}
        self.n_delivery, self.n_items = n_delivery, n_items
        self.n_locations = n_delivery + n_items
        self.n_zones = n_items // zone_size
        zone = np.concatenate([np.full(n_delivery, self.n_zones), np.arange(n_items) // zone_size])
        self.action_zone = {k: np.concatenate([[-1], zone]).astype(np.int32) for k in self.kinds}
        self.n_actions = {k: self.n_locations + 1 for k in self.kinds}
        self.loc_cell = np.concatenate([np.zeros(n_delivery), 1 + np.arange(n_items)]).astype(np.int64)
        self.n_requested, self.episode_steps = n_requested, episode_steps
        self.speed, self.max_wait = speed, max_wait
        self.obs_dim = {"agv": 4 + n_items + n_picker, "picker": 2 + n_items + n_agv}
        self.manager_obs_dim = 2 * n_agv + 2 * n_picker + n_items
        self.rng = np.random.default_rng(0)

    # -- protocol ---------------------------------------------------------
    def reset(self, seed: int | None = None) -> StepBatch:
        self.rng = np.random.default_rng(seed)
        na, npk = self.n_agents["agv"], self.n_agents["picker"]
        self.t = 0
        self.deliveries = 0
        self.agv_cell = np.zeros(na, np.int64)
        self.agv_carry = np.zeros(na, bool)
        self.agv_target = np.full(na, -1)    # location or -1
        self.agv_busy = np.zeros(na, np.int64)   # travel steps left
        self.agv_wait = np.zeros(na, np.int64)   # waiting at an item for a picker (steps waited + 1)
        self.pk_cell = np.zeros(npk, np.int64)
        self.pk_target = np.full(npk, -1)
        self.pk_busy = np.zeros(npk, np.int64)
        self.pk_wait = np.zeros(npk, np.int64)
        self.requested = np.zeros(self.n_items, bool)
        self.requested[self.rng.choice(self.n_items, self.n_requested, replace=False)] = True
        zero = {k: np.zeros(self.n_agents[k], np.float32) for k in self.kinds}
        return self._batch(zero, False)

    def step(self, actions: dict[str, np.ndarray]) -> StepBatch:
        mask = {k: self._mask(k) for k in self.kinds}
        rew = {k: np.full(self.n_agents[k], -0.001, np.float32) for k in self.kinds}
        for kind, busy, target, cell in (("agv", self.agv_busy, self.agv_target, self.agv_cell),
                                         ("picker", self.pk_busy, self.pk_target, self.pk_cell)):
            wait = self.agv_wait if kind == "agv" else self.pk_wait
            for i, a in enumerate(np.asarray(actions[kind]).tolist()):
                if busy[i] or wait[i] or a == 0 or not mask[kind][i, a]:
                    continue
                loc = a - 1
                if loc >= self.n_delivery and np.any(np.delete(target, i) == loc):
                    continue  # chosen by another agent of this kind in the same step: first wins
                target[i] = loc
                dist = abs(int(self.loc_cell[loc]) - int(cell[i]))
                busy[i] = max(1, -(-dist // self.speed))
        # travel
        for busy, target, cell, wait in ((self.agv_busy, self.agv_target, self.agv_cell, self.agv_wait),
                                         (self.pk_busy, self.pk_target, self.pk_cell, self.pk_wait)):
            moving = busy > 0
            busy[moving] -= 1
            arrived = moving & (busy == 0)
            cell[arrived] = self.loc_cell[target[arrived]]
            wait[arrived & (target >= self.n_delivery)] = 1
        # deliveries
        for i in range(self.n_agents["agv"]):
            if self.agv_busy[i] == 0 and self.agv_carry[i] and 0 <= self.agv_target[i] < self.n_delivery \
                    and self.agv_cell[i] == 0:
                self.agv_carry[i] = False
                self.agv_target[i] = -1
                rew["agv"][i] += 1.0
                self.deliveries += 1
                free = np.flatnonzero(~self.requested & ~self._agv_targets_items())
                self.requested[self.rng.choice(free)] = True
        # loading: an AGV and a picker waiting at the same item
        for i in np.flatnonzero(self.agv_wait > 0):
            loc = self.agv_target[i]
            pk = np.flatnonzero((self.pk_wait > 0) & (self.pk_target == loc))
            if self.agv_carry[i]:
                self.agv_wait[i] = 0  # cannot happen in this toy: loaded AGVs only target delivery
                continue
            if pk.size:
                j = pk[0]
                self.agv_carry[i] = True
                self.requested[loc - self.n_delivery] = False
                self.agv_wait[i] = 0
                self.agv_target[i] = -1
                self.pk_wait[j] = 0
                self.pk_target[j] = -1
                rew["agv"][i] += 0.0
                rew["picker"][j] += 0.1
        for wait, target in ((self.agv_wait, self.agv_target), (self.pk_wait, self.pk_target)):
            waiting = wait > 0
            wait[waiting] += 1
            gave_up = waiting & (wait > self.max_wait)
            wait[gave_up] = 0
            target[gave_up] = -1
        self.t += 1
        return self._batch(rew, self.t >= self.episode_steps)

    def manager_obs(self) -> np.ndarray:
        L = float(self.n_items)
        return np.concatenate([self.agv_cell / L, self.agv_target / L, self.pk_cell / L, self.pk_target / L,
                               self.requested]).astype(np.float32)

    def state(self) -> np.ndarray:
        return self.manager_obs()

    def pick_rate(self) -> float:
        return self.deliveries * 3600.0 / (5.0 * max(self.t, 1))

    # -- internals ---------------------------------------------------------
    def _agv_targets_items(self) -> np.ndarray:
        out = np.zeros(self.n_items, bool)
        t = self.agv_target[(self.agv_target >= self.n_delivery) & ~self.agv_carry]
        out[t - self.n_delivery] = True
        return out

    def _mask(self, kind: str) -> np.ndarray:
        n = self.n_agents[kind]
        m = np.zeros((n, self.n_actions[kind]), np.int8)
        m[:, 0] = 1
        if kind == "agv":
            for i in range(n):
                if self.agv_carry[i]:
                    m[i, 1:1 + self.n_delivery] = 1
                else:
                    others = np.delete(self.agv_target, i)
                    ok = self.requested.copy()
                    taken = others[others >= self.n_delivery] - self.n_delivery
                    ok[taken] = False
                    m[i, 1 + self.n_delivery:] = ok
        else:
            wanted = self._agv_targets_items()
            for i in range(n):
                others = np.delete(self.pk_target, i)
                ok = wanted.copy()
                taken = others[others >= self.n_delivery] - self.n_delivery
                ok[taken] = False
                m[i, 1 + self.n_delivery:] = ok
        return m

    def _batch(self, rew: dict[str, np.ndarray], done: bool) -> StepBatch:
        L = float(self.n_items)
        agv_obs = np.concatenate([
            np.stack([self.agv_cell / L, self.agv_carry, (self.agv_target + 1) / L, self.agv_wait > 0], 1),
            np.repeat(self.requested[None].astype(float), self.n_agents["agv"], 0),
            np.repeat((self.pk_cell / L)[None], self.n_agents["agv"], 0)], 1)
        wanted = self._agv_targets_items().astype(float)
        pk_obs = np.concatenate([
            np.stack([self.pk_cell / L, (self.pk_target + 1) / L], 1),
            np.repeat(wanted[None], self.n_agents["picker"], 0),
            np.repeat((self.agv_cell / L)[None], self.n_agents["picker"], 0)], 1)
        deciding = {"agv": (self.agv_busy == 0) & (self.agv_wait == 0),
                    "picker": (self.pk_busy == 0) & (self.pk_wait == 0)}
        return StepBatch(obs={"agv": agv_obs.astype(np.float32), "picker": pk_obs.astype(np.float32)},
                         mask={k: self._mask(k) for k in self.kinds}, reward=rew, deciding=deciding,
                         done=done, elapsed_s=5.0)


def random_valid_pick_rate(env: ToyEnv, episodes: int, seed: int) -> float:
    """Mean pick rate of uniformly random valid actions (the no-op included)."""
    rng = np.random.default_rng(seed)
    rates = []
    for e in range(episodes):
        b = env.reset(seed=10_000 + e)
        while not b.done:
            acts = {}
            for k in env.kinds:
                m = b.mask[k].astype(float)
                acts[k] = np.array([rng.choice(len(row), p=row / row.sum()) for row in m])
            b = env.step(acts)
        rates.append(env.pick_rate())
    return float(np.mean(rates))
