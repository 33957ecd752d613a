"""Coordinated Nearest (CN): NL with picker-AGV coordination, the strongest PTG heuristic shipped.

A PTG pick needs a picker and an AGV at the same place, so each side weighs the other's travel:

* an AGV with item lines left goes to the line that minimises its own travel plus ``weight``
  times the walk of the nearest picker to it (from the picker's target, or where it stands
  when free); with its order complete it goes to the nearest delivery location, as NL does;
* a free picker goes where the pick can start soonest: the location among those its mask
  allows whose ``max(own arrival, arrival of the AGV headed there)`` is earliest. Pickers
  deciding in one step never choose the same location.

Without the coordination (``weight=0, soonest_pick=False``) it is NL move for move (tested).
The default ``weight=2`` was the best of 1, 2, 3 and 5 on seeds 1000-1019 of PTG Medium and
Large (Medium 1,258 / 1,273 / 1,268 / 1,266; Large 1,194 / 1,219 / 1,216 / 1,212), seeds that
no reported figure uses.
On FM's own 100 episodes it adds +3.6% to FM on PTG Medium and +3.9% on PTG Large
(``benchmarks/results/ptg_coordination_probe.txt``). It reads the simulator's state through
the ``PTGEnv`` it was reset with, as FM and PDM do; the learners' coordination features
(``warehouse.envs.ptg.coordination``) carry the same two numbers from observations alone.
"""

from __future__ import annotations

import numpy as np

from warehouse.heuristics.nearest import NearestLocation


class CoordinatedNearest(NearestLocation):
    def __init__(self, weight: float = 2.0, soonest_pick: bool = True) -> None:
        super().__init__()
        if not np.isfinite(weight) or weight < 0:
            raise ValueError(f"weight (metres of picker walk per metre of AGV travel) must be >= 0, got {weight}")
        self.weight, self.soonest_pick = float(weight), bool(soonest_pick)

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = super().act(obs, mask)   # NL's choices; replaced below where coordination has a say
        env, sim = self.env, self.env.sim
        stands = np.where(sim.pk_tgt >= 0, sim.pk_tgt, sim.pk_loc)
        picker_walk = self._from[stands].min(0)                  # [L] metres from the nearest picker
        m = np.asarray(mask["agv"]) != 0
        first_item = env.layout.n_delivery                       # locations 0..n_delivery-1 are delivery points
        for v in range(env.n_agents["agv"]):
            valid = m[v, 1:]
            if not valid[first_item:].any():                     # delivering, or nothing to do: NL's choice
                continue
            score = np.where(valid, self._from[int(sim.cur[v])] + self.weight * picker_walk, np.inf)
            out["agv"][v] = int(np.argmin(score)) + 1
        if self.soonest_pick:
            out["picker"] = self._soonest_picks(np.asarray(mask["picker"]) != 0)
        return out

    def _soonest_picks(self, m: np.ndarray) -> np.ndarray:
        sim, V = self.env.sim, self.env.n_agents["agv"]
        agv_there = np.full(sim.L, np.inf)                       # when an AGV headed to the location is there
        for v in np.flatnonzero(sim.agv_tgt >= 0):
            t = int(sim.agv_tgt[v])
            agv_there[t] = min(agv_there[t], max(float(sim.agv_arrive_t[v]), sim.t))
        agv_there = np.where(np.isfinite(agv_there), agv_there, sim.t)
        actions = np.zeros(m.shape[0], np.int64)
        taken = np.zeros(sim.L, bool)
        for p in range(m.shape[0]):
            valid = m[p, 1:] & ~taken
            if not valid.any():
                continue
            arrive = sim.t + self._from[int(sim.cur[V + p])] / sim.p.picker_speed
            loc = int(np.argmin(np.where(valid, np.maximum(arrive, agv_there), np.inf)))
            actions[p] = loc + 1
            taken[loc] = True
        return actions
